"""Trapezoidal velocity profile against its closed forms (SPEC §8)."""

import numpy as np
import pytest

from ballcatch.planning import TrapezoidPlanner
from ballcatch.planning.trapezoid import cruise_speed_for, minimum_time

V_REF = 1.0 / 0.7  # (qF - q0)/(tf - ta) for the reference example


def test_reference_example_cruise_velocity_and_acceleration():
    traj = TrapezoidPlanner(duration=1.0, ta=0.3).plan([0.0], [1.0])
    assert traj.cruise_velocity[0] == pytest.approx(V_REF, rel=1e-12)
    assert traj.acceleration[0] == pytest.approx(V_REF / 0.3, rel=1e-12)
    t = np.array([0.0, 0.15, 0.3, 0.5, 0.85, 1.0])
    pos, vel, acc = traj.sample(t)
    a = V_REF / 0.3
    expected_pos = [0.0, a * 0.15**2 / 2, a * 0.3**2 / 2, 0.5, 1.0 - a * 0.15**2 / 2, 1.0]
    np.testing.assert_allclose(pos[:, 0], expected_pos, atol=1e-12)
    np.testing.assert_allclose(vel[:, 0], [0.0, a * 0.15, V_REF, V_REF, a * 0.15, 0.0], atol=1e-12)
    np.testing.assert_allclose(acc[:, 0], [a, a, 0.0, 0.0, -a, -a], atol=1e-12)


def test_cruise_speed_form_derives_ta():
    # V = 1.2 rad/s over 1 rad in 1 s: ta = tf - dq/V = 1 - 1/1.2
    traj = TrapezoidPlanner(duration=1.0, cruise_speed=1.2).plan([0.0], [1.0])
    assert traj.ta[0] == pytest.approx(1.0 - 1.0 / 1.2, rel=1e-12)
    pos, vel, _ = traj.sample(np.array([1.0]))
    assert pos[0, 0] == pytest.approx(1.0, abs=1e-12) and vel[0, 0] == pytest.approx(0.0, abs=1e-12)
    # the two forms agree: ta from V back to V from ta
    back = TrapezoidPlanner(duration=1.0, ta=float(traj.ta[0])).plan([0.0], [1.0])
    assert back.cruise_velocity[0] == pytest.approx(1.2, rel=1e-12)


def test_negative_displacement_uses_magnitudes():
    traj = TrapezoidPlanner(duration=2.0, cruise_speed=0.7).plan([0.5], [-0.5])  # |dq|/tf = 0.5
    assert traj.cruise_velocity[0] == pytest.approx(-0.7)
    assert traj.ta[0] == pytest.approx(2.0 - 1.0 / 0.7)
    pos, vel, _ = traj.sample(np.array([0.0, 1.0, 2.0]))
    np.testing.assert_allclose(pos[:, 0], [0.5, 0.0, -0.5], atol=1e-12)
    assert vel[1, 0] == pytest.approx(-0.7)


def test_triangular_limit_is_feasible():
    traj = TrapezoidPlanner(duration=1.0, cruise_speed=2.0).plan([0.0], [1.0])  # V = 2 dq/tf
    assert traj.ta[0] == pytest.approx(0.5)
    pos, vel, _ = traj.sample(np.array([0.5, 1.0]))
    assert pos[0, 0] == pytest.approx(0.5) and vel[0, 0] == pytest.approx(2.0)
    assert pos[1, 0] == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("speed", "match"),
    [(1.0, r"must be > \|qF - q0\|/tf = 1 rad/s"), (0.4, "lower bound"),
     (2.01, r"must be <= 2\|qF - q0\|/tf = 2 rad/s"), (-3.0, "upper bound")],
)
def test_cruise_speed_feasibility_errors_name_the_bound(speed, match):
    with pytest.raises(ValueError, match=match):
        TrapezoidPlanner(duration=1.0, cruise_speed=speed).plan([0.0], [1.0])


def test_error_names_the_infeasible_joint():
    with pytest.raises(ValueError, match="joint 1"):
        TrapezoidPlanner(duration=1.0, cruise_speed=1.5).plan([0.0, 0.0], [1.0, 2.0])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"duration": 1.0, "ta": 0.6}, r"ta = 0.6 s exceeds tf/2 = 0.5 s"),
     ({"duration": 1.0, "ta": 0.0}, "ta must be"),
     ({"duration": -1.0, "ta": 0.3}, "duration must be"),
     ({"duration": 1.0}, "give \\(duration, ta\\)"),
     ({"duration": 1.0, "ta": 0.3, "cruise_speed": 1.2}, "give \\(duration, ta\\)"),
     ({"vmax": 1.0, "amax": 1.0, "sync": "bogus"}, "sync must be")],
)
def test_bad_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        TrapezoidPlanner(**kwargs)


def test_duration_shorter_than_limits_allow():
    with pytest.raises(ValueError, match="shorter than the minimum 2 s"):
        TrapezoidPlanner(vmax=1.0, amax=1.0, duration=1.5).plan([0.0], [1.0])


def test_minimum_time_closed_forms():
    # trapezoid: 2 rad, vmax 1, amax 2 -> 2/1 + 1/2 = 2.5 s; triangular: 0.25 rad -> 2 sqrt(0.25/2)
    np.testing.assert_allclose(
        minimum_time(np.array([2.0, 0.25, -2.0]), np.ones(3), np.full(3, 2.0)),
        [2.5, 2 * np.sqrt(0.125), 2.5], rtol=1e-12)


def test_time_optimal_single_joint_reaches_limits():
    traj = TrapezoidPlanner(vmax=1.0, amax=2.0).plan([0.0], [2.0])
    assert traj.duration == pytest.approx(2.5)
    vpk, apk = traj.peaks()
    assert vpk[0] == pytest.approx(1.0) and apk[0] == pytest.approx(2.0)


def test_cruise_speed_for_solves_the_quadratic():
    dq, tf, a = np.array([0.3, 1.0]), 3.0, np.array([2.0, 0.5])
    V = cruise_speed_for(dq, tf, a)
    np.testing.assert_allclose(V * (tf - V / a), dq, rtol=1e-12)  # dq = V (tf - ta)


def _dense(traj, n=20001):
    t = np.linspace(0.0, traj.duration, n)
    return (t, *traj.sample(t))


def test_time_sync_slowest_joint_sets_time_and_limits_hold():
    rng = np.random.default_rng(7)
    for _ in range(20):
        q0, qf = rng.uniform(-2, 2, 3), rng.uniform(-2, 2, 3)
        vmax, amax = rng.uniform(0.5, 2, 3), rng.uniform(1, 6, 3)
        traj = TrapezoidPlanner(vmax=vmax, amax=amax).plan(q0, qf)
        assert traj.duration == pytest.approx(np.max(minimum_time(qf - q0, vmax, amax)), rel=1e-12)
        t, pos, vel, acc = _dense(traj)
        np.testing.assert_allclose(pos[-1], qf, atol=1e-12)
        np.testing.assert_allclose(vel[-1], 0.0, atol=1e-12)
        assert np.all(np.abs(vel) <= vmax * (1 + 1e-12))
        assert np.all(np.abs(acc) <= amax * (1 + 1e-12))
        # all joints arrive together: none is at rest at its goal before the end
        before = traj.sample(np.array([traj.duration * (1 - 1e-3)]))[1][0]
        assert np.all(np.abs(before) > 0)


def test_phase_sync_is_a_straight_line_in_joint_space():
    q0, qf = np.array([0.0, 1.0, -0.5]), np.array([1.0, -1.0, 0.5])
    vmax, amax = np.array([1.3, 1.3, 1.1]), np.array([6.5, 6.5, 5.7])
    traj = TrapezoidPlanner(vmax=vmax, amax=amax, sync="phase").plan(q0, qf)
    _, pos, vel, acc = _dense(traj, 2001)
    s = (pos - q0) / (qf - q0)
    np.testing.assert_allclose(s, s[:, :1].repeat(3, axis=1), atol=1e-12)
    assert np.all(np.abs(vel) <= vmax * (1 + 1e-12)) and np.all(np.abs(acc) <= amax * (1 + 1e-12))
    timed = TrapezoidPlanner(vmax=vmax, amax=amax).plan(q0, qf)
    assert traj.duration >= timed.duration * (1 - 1e-12)


def test_joint_that_does_not_move_stays():
    traj = TrapezoidPlanner(duration=1.0, cruise_speed=[1.5, 7.0]).plan([0.0, 0.2], [1.0, 0.2])
    _, pos, vel, acc = _dense(traj, 101)
    assert np.all(pos[:, 1] == 0.2) and np.all(vel[:, 1] == 0) and np.all(acc[:, 1] == 0)


def test_nonzero_boundary_velocity_rejected():
    with pytest.raises(ValueError, match="rest to rest; v0 must be 0"):
        TrapezoidPlanner(duration=1.0, ta=0.3).plan([0.0], [1.0], v0=[0.1])
