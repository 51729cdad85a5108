"""Properties every registered planner shares: boundaries, continuity, rates, batching."""

import numpy as np
import pytest

from ballcatch.planning import (
    PLANNERS,
    JointLimits,
    JointTrajectory,
    Planner,
    make_planner,
    planner_from_limits,
)
from ballcatch.robot import CYTON_3DOF, CYTON_3DOF_REALISTIC

Q0 = np.array([0.1, -0.4, 0.8])
QF = np.array([1.0, 0.6, -0.7])
PARAMS = {
    "linear": {"duration": 1.2},
    "quintic": {"duration": 1.2},
    "trapezoid": {"duration": 1.2, "ta": 0.35},
    "ruckig": {"vmax": [2.0, 2.0, 2.0], "amax": [8.0, 8.0, 8.0], "jmax": [80.0, 80.0, 80.0],
               "duration": 1.2},
}


def test_registry_names():
    assert list(PLANNERS) == ["linear", "quintic", "trapezoid", "ruckig"]
    for name, cls in PLANNERS.items():
        assert cls.name == name
    with pytest.raises(ValueError, match="unknown planner 'spline'; valid: linear, quintic"):
        make_planner("spline")


@pytest.mark.parametrize("name", list(PLANNERS))
def test_protocols_boundaries_and_duration(name):
    planner = make_planner(name, **PARAMS[name])
    assert isinstance(planner, Planner)
    traj = planner.plan(Q0, QF)
    assert isinstance(traj, JointTrajectory)
    assert traj.n_joints == 3
    assert traj.duration == pytest.approx(1.2, rel=1e-9)
    pos, vel, acc = traj.sample(np.array([0.0, traj.duration]))
    np.testing.assert_allclose(pos, [Q0, QF], atol=1e-9)
    if name != "linear":  # linear interpolation has no rest at its ends
        np.testing.assert_allclose(vel, 0.0, atol=1e-9)


@pytest.mark.parametrize("name", list(PLANNERS))
def test_continuity_and_consistent_rates(name):
    traj = make_planner(name, **PARAMS[name]).plan(Q0, QF)
    h = traj.duration / 20000
    t = np.arange(20001) * h
    pos, vel, acc = traj.sample(t)
    vpk, apk = traj.peaks()
    # Lipschitz bounds: a jump in position or velocity would break them
    assert np.all(np.abs(np.diff(pos, axis=0)) <= vpk * h * (1 + 1e-6) + 1e-12)
    if name != "linear":
        assert np.all(np.abs(np.diff(vel, axis=0)) <= apk * h * (1 + 1e-6) + 1e-12)
    # velocity is the derivative of position (central differences, interior)
    dpos = (pos[2:] - pos[:-2]) / (2 * h)
    np.testing.assert_allclose(dpos, vel[1:-1], atol=max(apk) * h * 2 + 1e-9)
    # peaks agree with the samples
    np.testing.assert_allclose(np.abs(vel).max(axis=0), vpk, rtol=1e-6, atol=1e-12)


@pytest.mark.parametrize("name", list(PLANNERS))
def test_batched_sampling_equals_loop(name):
    traj = make_planner(name, **PARAMS[name]).plan(Q0, QF)
    t = np.random.default_rng(0).uniform(-0.2, 1.4, size=(4, 5))
    pos, vel, acc = traj.sample(t)
    assert pos.shape == vel.shape == acc.shape == (4, 5, 3)
    for idx in np.ndindex(t.shape):
        p1, v1, a1 = traj.sample(np.array([t[idx]]))
        np.testing.assert_allclose(pos[idx], p1[0], atol=1e-12)
        np.testing.assert_allclose(vel[idx], v1[0], atol=1e-12)
        np.testing.assert_allclose(acc[idx], a1[0], atol=1e-12)
    # clamping: before the start is the start, after the end is the end
    p, _, _ = traj.sample(np.array([-1.0, 10.0]))
    np.testing.assert_allclose(p, [Q0, QF], atol=1e-9)


@pytest.mark.parametrize("name", ["quintic", "trapezoid", "ruckig"])
def test_synchronised_arrival(name):
    traj = make_planner(name, **PARAMS[name]).plan(Q0, QF)
    t = np.linspace(0, traj.duration, 2001)
    pos, _, _ = traj.sample(t)
    arrived = np.abs(pos - QF) < 1e-9
    first = np.array([t[np.argmax(arrived[:, j])] for j in range(3)])
    np.testing.assert_allclose(first, traj.duration, rtol=1e-12)


def test_planner_from_limits_needs_the_right_limits():
    lim = JointLimits.from_arm(CYTON_3DOF)
    assert isinstance(planner_from_limits("linear", lim), Planner)
    with pytest.raises(ValueError, match=r"missing amax \(acceleration\); arm 'cyton-3dof' has"):
        planner_from_limits("trapezoid", CYTON_3DOF)
    with pytest.raises(ValueError, match="missing amax .*jmax"):
        planner_from_limits("ruckig", CYTON_3DOF)
    traj = planner_from_limits("trapezoid", CYTON_3DOF_REALISTIC).plan(Q0, QF)
    vpk, apk = traj.peaks()
    assert np.all(vpk <= CYTON_3DOF_REALISTIC.max_speed * (1 + 1e-12))
    assert np.all(apk <= CYTON_3DOF_REALISTIC.max_accel * (1 + 1e-12))
    assert np.any(np.isclose(vpk, CYTON_3DOF_REALISTIC.max_speed))  # least time: a limit is hit
