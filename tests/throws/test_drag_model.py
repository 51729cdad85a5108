"""The quadratic-drag ball model against scipy's ODE solver, the drag-free limit, batch == loop."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ballcatch.throws import G, landing_grid, position, time_at_height, velocity
from ballcatch.throws.drag import (
    BALLS,
    DragModel,
    drag_acceleration,
    drag_model,
    drag_time_at_height,
    drag_trajectory,
    rk4_step,
)


def _rhs(k):
    def f(_t, y):
        v = y[3:]
        return np.concatenate((v, -k * np.linalg.norm(v) * v - [0.0, 0.0, G]))
    return f


def test_preset_constants_by_hand():
    # k = rho Cd pi r² / (2 m)
    k_tennis = 1.2 * 0.5 * math.pi * 0.0335**2 / (2 * 0.057)
    assert BALLS["tennis"].k == pytest.approx(k_tennis, rel=1e-15)
    assert BALLS["tennis"].k == pytest.approx(0.018556, abs=1e-6)
    assert BALLS["foam"].k == pytest.approx(1.2 * 0.5 * math.pi * 0.035**2 / (2 * 0.010), rel=1e-15)
    assert DragModel(mass=1.0, radius=1.0, cd=2.0, rho=1.0).k == pytest.approx(math.pi)
    assert drag_model("foam") is BALLS["foam"]
    custom = DragModel(mass=0.2, radius=0.1)
    assert drag_model(custom) is custom


@pytest.mark.parametrize("kwargs, match", [
    ({"mass": 0.0, "radius": 0.03}, "mass"),
    ({"mass": 0.05, "radius": -1.0}, "radius"),
    ({"mass": 0.05, "radius": 0.03, "cd": float("nan")}, "cd"),
    ({"mass": 0.05, "radius": 0.03, "rho": -1.2}, "rho"),
])
def test_model_validation(kwargs, match):
    with pytest.raises(ValueError, match=match):
        DragModel(**kwargs)


def test_unknown_ball_and_bad_times():
    with pytest.raises(ValueError, match="valid: tennis, foam"):
        drag_model("golf")
    p0, v0 = np.zeros((1, 3)), np.ones((1, 3))
    with pytest.raises(ValueError, match="non-decreasing"):
        drag_trajectory(p0, v0, np.array([0.2, 0.1]), "tennis")
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        drag_trajectory(np.zeros(3), v0, np.array([0.1]), "tennis")


def test_acceleration_is_gravity_plus_drag_against_velocity():
    v = np.array([[3.0, -4.0, 0.0]])
    a = drag_acceleration(v, 0.1)
    np.testing.assert_allclose(a, [[-0.1 * 5 * 3, 0.1 * 5 * 4, -G]], rtol=1e-15)


@pytest.mark.parametrize("ball", ["tennis", "foam"])
def test_trajectory_matches_solve_ivp(ball):
    ts = landing_grid().subset([0, 100, 157, 314])
    k = BALLS[ball].k
    t = np.array([0.0, 0.0123, 0.25, 0.5, 0.7777, 1.0])  # not multiples of the step
    pos, vel = drag_trajectory(ts.p0, ts.v, t, ball)
    assert pos.shape == vel.shape == (6, 4, 3)
    for i in range(4):
        sol = solve_ivp(_rhs(k), (0, 1.0), np.concatenate((ts.p0[i], ts.v[i])), method="DOP853",
                        t_eval=t, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(pos[:, i], sol.y[:3].T, rtol=1e-9, atol=1e-10)
        np.testing.assert_allclose(vel[:, i], sol.y[3:].T, rtol=1e-9, atol=1e-10)
    # Drag slows the ball: it lands short of the drag-free landing point.
    assert np.all(pos[-1, :, 2] < 0.0)


def test_drag_free_limit_equals_the_parabola():
    ts = landing_grid()
    t = np.linspace(0.0, 1.2, 13)
    pos, vel = drag_trajectory(ts.p0, ts.v, t, 0.0)
    tt = np.broadcast_to(t[:, None], (13, len(ts)))
    np.testing.assert_allclose(pos, position(ts.p0[None], ts.v[None], tt), atol=1e-12)
    np.testing.assert_allclose(vel, velocity(ts.v[None], tt), atol=1e-12)
    # A tiny k moves the path by O(k): continuity of the limit.
    small, _ = drag_trajectory(ts.p0, ts.v, t, 1e-9)
    assert 0 < np.abs(small - pos).max() < 1e-7


def test_batch_equals_loop_bitwise_and_per_trial_k():
    ts = landing_grid()
    idx = [3, 77, 200]
    t = np.linspace(0, 0.9, 10)
    k = np.array([0.0, BALLS["tennis"].k, BALLS["foam"].k])
    pos, vel = drag_trajectory(ts.p0[idx], ts.v[idx], t, k)
    for j, i in enumerate(idx):
        p1, v1 = drag_trajectory(ts.p0[[i]], ts.v[[i]], t, float(k[j]))
        assert np.array_equal(p1[:, 0], pos[:, j]) and np.array_equal(v1[:, 0], vel[:, j])


def test_rk4_step_with_per_trial_steps():
    p, v = np.zeros((2, 3)), np.array([[1.0, 2.0, 3.0], [1.0, 2.0, 3.0]])
    h = np.array([0.01, 0.02])
    p1, v1 = rk4_step(p, v, h, 0.1)
    for i in range(2):
        q, w = rk4_step(p[[i]], v[[i]], float(h[i]), 0.1)
        np.testing.assert_array_equal(q[0], p1[i])
        np.testing.assert_array_equal(w[0], v1[i])


def test_time_at_height_matches_solve_ivp_event():
    ts = landing_grid().subset([0, 157, 314])
    k = BALLS["tennis"].k
    t_hit, p_hit, ok = drag_time_at_height(ts.p0, ts.v, 0.1773, "tennis")
    assert ok.all()

    def event(_t, y):
        return y[2] - 0.1773
    event.direction = -1
    for i in range(3):
        sol = solve_ivp(_rhs(k), (0, 3.0), np.concatenate((ts.p0[i], ts.v[i])), method="DOP853",
                        events=event, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(t_hit[i], sol.t_events[0][0], atol=1e-9)
        np.testing.assert_allclose(p_hit[i], sol.y_events[0][0][:3], atol=1e-8)
    # Drag-free: the closed form of ballcatch.throws.
    t0, _, ok0 = drag_time_at_height(ts.p0, ts.v, 0.5, 0.0)
    t_ref, _ = time_at_height(ts.p0, ts.v, 0.5)
    assert ok0.all()
    np.testing.assert_allclose(t0, t_ref, atol=1e-12)
    # A height never reached.
    assert not drag_time_at_height(ts.p0, ts.v, 50.0, "tennis", t_max=2.0)[2].any()
