"""Quintic polynomial against closed forms (SPEC §8)."""

import numpy as np
import pytest

from ballcatch.planning import QuinticPlanner
from ballcatch.planning.quintic import REST_PEAK_ACCELERATION, REST_PEAK_VELOCITY


def test_rest_to_rest_equals_closed_form():
    q0, qf, T = np.array([0.2, -1.0]), np.array([1.4, 0.5]), 1.7
    traj = QuinticPlanner(duration=T).plan(q0, qf)
    t = np.linspace(0, T, 301)
    tau = (t / T)[:, None]
    d = qf - q0
    pos, vel, acc = traj.sample(t)
    np.testing.assert_allclose(pos, q0 + d * (10 * tau**3 - 15 * tau**4 + 6 * tau**5), atol=1e-12)
    np.testing.assert_allclose(vel, d / T * (30 * tau**2 - 60 * tau**3 + 30 * tau**4), atol=1e-11)
    np.testing.assert_allclose(acc, d / T**2 * (60 * tau - 180 * tau**2 + 120 * tau**3), atol=1e-10)


def test_rest_to_rest_peaks():
    traj = QuinticPlanner(duration=2.0).plan([0.0, 1.0], [1.0, -2.0])
    vpk, apk = traj.peaks()
    np.testing.assert_allclose(vpk, 15 / 8 * np.array([1.0, 3.0]) / 2.0, rtol=1e-12)
    np.testing.assert_allclose(apk, 10 / np.sqrt(3) * np.array([1.0, 3.0]) / 4.0, rtol=1e-10)
    _, vel, _ = traj.sample(np.array([1.0]))  # peak velocity at mid-time
    np.testing.assert_allclose(np.abs(vel[0]), 15 / 8 * np.array([1.0, 3.0]) / 2.0, rtol=1e-12)


def test_boundary_conditions_with_rates():
    rng = np.random.default_rng(3)
    for _ in range(25):
        q0, qf, v0, vf, a0, af = rng.normal(size=(6, 3))
        T = rng.uniform(0.2, 3.0)
        traj = QuinticPlanner(duration=T).plan(q0, qf, v0=v0, vf=vf, a0=a0, af=af)
        pos, vel, acc = traj.sample(np.array([0.0, T]))
        np.testing.assert_allclose(pos, [q0, qf], atol=1e-9)
        np.testing.assert_allclose(vel, [v0, vf], atol=1e-9)
        np.testing.assert_allclose(acc, [a0, af], atol=1e-8)


def test_shortest_rest_duration_closed_form():
    dq = np.array([1.0, 0.2])
    vmax, amax = np.array([1.0, 1.0]), np.array([20.0, 20.0])
    traj = QuinticPlanner(vmax=vmax, amax=amax).plan([0.0, 0.0], dq)
    assert traj.duration == pytest.approx(REST_PEAK_VELOCITY * 1.0)  # velocity-bound
    traj = QuinticPlanner(vmax=10.0, amax=2.0).plan([0.0], [1.0])
    assert traj.duration == pytest.approx(np.sqrt(REST_PEAK_ACCELERATION / 2.0))  # accel-bound
    vpk, apk = traj.peaks()
    assert apk[0] == pytest.approx(2.0, rel=1e-9) and vpk[0] < 10.0


def test_shortest_duration_with_rates_is_tight():
    vmax, amax = np.array([1.0, 1.5]), np.array([3.0, 3.0])
    planner = QuinticPlanner(vmax=vmax, amax=amax)
    traj = planner.plan([0.0, 0.5], [1.0, -0.5], v0=[0.4, -0.2], a0=[0.5, 0.0])
    vpk, apk = traj.peaks()
    assert np.all(vpk <= vmax * (1 + 1e-6)) and np.all(apk <= amax * (1 + 1e-6))
    # 1 % shorter violates a limit
    shorter = QuinticPlanner(duration=traj.duration * 0.99).plan(
        [0.0, 0.5], [1.0, -0.5], v0=[0.4, -0.2], a0=[0.5, 0.0])
    v2, a2 = shorter.peaks()
    assert np.any(v2 > vmax) or np.any(a2 > amax)


def test_infeasible_start_velocity():
    with pytest.raises(ValueError, match="no duration"):
        QuinticPlanner(vmax=1.0, amax=1.0).plan([0.0], [1.0], v0=[2.0])


@pytest.mark.parametrize(("kwargs", "match"), [
    ({}, "give a duration"), ({"duration": 0.0}, "duration must be"),
    ({"duration": 1.0, "vmax": 1.0}, "not both"), ({"duration": float("nan")}, "duration must be")])
def test_bad_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        QuinticPlanner(**kwargs)


def test_bad_joint_vectors():
    with pytest.raises(ValueError, match="qf must have 2 joint values"):
        QuinticPlanner(duration=1.0).plan([0.0, 0.0], [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="v0 must be finite"):
        QuinticPlanner(duration=1.0).plan([0.0], [1.0], v0=[np.nan])
