"""The feasibility bound: exact distance to the reach box, against brute force and IK."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from ballcatch.control import ee_speed_bound
from ballcatch.robot import (
    CYTON_3DOF,
    CYTON_3DOF_RELAXED,
    STANDARD_POSE,
    forward,
    ik_all,
    within_limits,
)
from ballcatch.sim import SimConfig
from ballcatch.study.feasibility import feasibility, min_distance_to_box, reach_displacement
from ballcatch.throws import landing_grid, position, throw_to

ARM = CYTON_3DOF


def _random_box(rng):
    c = rng.uniform(ARM.q_min, ARM.q_max)
    w = rng.uniform(0, 1.5, 3) * rng.integers(0, 2, 3)  # some joints frozen
    return np.maximum(ARM.q_min, c - w), np.minimum(ARM.q_max, c + w)


def _brute_force(p, lo, hi, n=31):
    g = [np.linspace(lo[i], hi[i], n) for i in range(3)]
    q = np.stack(np.meshgrid(*g, indexing="ij"), -1).reshape(-1, 3)
    d = np.linalg.norm(forward(ARM, q) - p, axis=-1)
    j = int(np.argmin(d))
    res = minimize(lambda x: np.sum((forward(ARM, x) - p) ** 2), q[j], method="L-BFGS-B",
                   bounds=list(zip(lo, hi, strict=True)), options={"ftol": 1e-15, "gtol": 1e-12})
    return min(float(d[j]), float(np.sqrt(res.fun)))


def test_exact_minimum_matches_brute_force_optimisation():
    rng = np.random.default_rng(2)
    n = 120
    boxes = [_random_box(rng) for _ in range(n)]
    lo = np.stack([b[0] for b in boxes])
    hi = np.stack([b[1] for b in boxes])
    p = rng.uniform([-0.8, -0.8, -0.3], [0.8, 0.8, 0.9], (n, 3))
    d = min_distance_to_box(ARM, p, lo, hi)
    for i in range(n):
        best = _brute_force(p[i], lo[i], hi[i])
        assert d[i] <= best + 1e-12  # a lower bound of every reachable distance ...
        assert best - d[i] < 1e-7  # ... and attained (the true minimum)


def test_distance_is_zero_exactly_when_ik_has_a_solution_in_the_box():
    rng = np.random.default_rng(3)
    n = 2000
    lo, hi = zip(*(_random_box(rng) for _ in range(n)), strict=True)
    lo, hi = np.array(lo), np.array(hi)
    # Half the points are FK of a configuration inside the box: reachable for sure.
    q_in = lo + (hi - lo) * rng.uniform(size=(n, 3))
    p = np.where(np.arange(n)[:, None] % 2 == 0, forward(ARM, q_in),
                 rng.uniform([-0.6, -0.6, -0.2], [0.6, 0.6, 0.8], (n, 3)))
    d = min_distance_to_box(ARM, p, lo, hi)
    sols, valid = ik_all(ARM, p)
    in_box = valid & within_limits(ARM, sols) & np.all(
        (sols >= lo[:, None] - 1e-9) & (sols <= hi[:, None] + 1e-9), axis=-1)
    reach = in_box.any(axis=1)
    assert reach[::2].all() and (d[::2] < 1e-9).all()
    far = d > 1e-6
    assert not np.any(far & reach)  # positive distance: no IK solution in the box
    assert np.all(reach | (d > 0))


def test_reach_displacement_speed_and_accel_profiles():
    v, a = np.array([1.0, 2.0, 0.5]), np.array([2.0, 2.0, 10.0])
    t = np.array([0.0, 0.25, 0.5, 2.0])
    np.testing.assert_allclose(reach_displacement(t, v), t[:, None] * v)
    s = reach_displacement(t, v, a)
    # Joint 0: ramp to 1 rad/s takes 0.5 s: s = a t^2/2 below, v t - v^2/(2a) above.
    np.testing.assert_allclose(s[:, 0], [0.0, 0.0625, 0.25, 2.0 - 0.25])
    np.testing.assert_allclose(s[:, 2], [0.0, 0.25 * 0.5 - 0.25 / 20, 0.25 - 0.25 / 20,
                                          1.0 - 0.25 / 20])
    # inf acceleration = no acceleration limit on that joint.
    np.testing.assert_allclose(reach_displacement(t, v, np.array([np.inf, 2.0, 10.0]))[:, 0],
                               t * 1.0)


def test_throw_through_the_start_end_effector_is_feasible_early():
    cfg = SimConfig(arm=ARM)
    ee = forward(ARM, STANDARD_POSE)
    # A ball flying through the start end-effector position at t = 0.7 s.
    t_hit = 0.7
    p0 = np.array([0.0, 4.0, 0.0])
    v = (ee - p0 + np.array([0, 0, 0.5 * 9.81 * t_hit**2])) / t_hit
    f = feasibility(ARM, p0[None], v[None], STANDARD_POSE[None], ARM.max_speed[None],
                    config=cfg)
    assert f.feasible[0, 0]
    assert f.earliest_time[0, 0] <= f.path_time[0, 0] <= t_hit + 1e-12
    # Independent lower bound: in time t the end-effector moves at most V t, V the
    # end-effector speed bound of the limits, so the ball must be within R + V t of ee.
    V = float(ee_speed_bound(ARM, ARM.max_speed))
    ts = np.arange(0, 1001) * 1e-3
    gap = np.linalg.norm(position(p0, v, ts) - ee, axis=-1)
    t_min = ts[np.argmax(gap <= cfg.capture_radius + V * ts)]
    # ... and the ball must be inside the workspace sphere (+ R).
    inside = np.linalg.norm(position(p0, v, ts) - ARM.shoulder, axis=-1) <= ARM.reach + 0.01
    t_in = ts[np.argmax(inside)]
    assert max(t_min, t_in) <= f.earliest_time[0, 0] <= t_hit
    # ee0 sits just inside the sphere (0.564 of 0.583 m from the shoulder): the ball
    # enters only a few ms before it gets there, so the earliest catch is close to t_hit.
    assert t_hit - f.earliest_time[0, 0] < 0.02


def test_far_throw_is_infeasible_and_relaxed_limits_dominate():
    far = throw_to((0.7, -1.0))  # lands 1.2 m from the base, far out of reach
    f = feasibility(ARM, far.p0, far.v, STANDARD_POSE[None], CYTON_3DOF_RELAXED.max_speed[None])
    assert not f.feasible[0, 0] and np.isnan(f.earliest_time[0, 0])
    grid = landing_grid()
    q0 = np.stack([STANDARD_POSE, STANDARD_POSE])
    speeds = np.stack([ARM.max_speed, CYTON_3DOF_RELAXED.max_speed])
    g = feasibility(ARM, grid.p0, grid.v, q0, speeds)
    slow, fast = g.feasible[:, 0], g.feasible[:, 1]
    assert np.all(fast | ~slow) and fast.sum() > slow.sum() > 0 and (~fast).sum() > 0
    both = slow & fast
    assert np.all(g.earliest_time[both, 1] <= g.earliest_time[both, 0])
    # The relaxed bound is never earlier than the path becomes reachable at all.
    assert np.all(g.path_time[both, 1] >= g.earliest_time[both, 1])


@pytest.mark.parametrize("radius", [0.01, 0.05])
def test_bigger_capture_radius_is_never_harder(radius):
    grid = landing_grid()
    small = feasibility(ARM, grid.p0, grid.v, STANDARD_POSE[None], ARM.max_speed[None],
                        config=SimConfig(arm=ARM, capture_radius=0.005))
    big = feasibility(ARM, grid.p0, grid.v, STANDARD_POSE[None], ARM.max_speed[None],
                      config=SimConfig(arm=ARM, capture_radius=radius))
    assert np.all(big.feasible | ~small.feasible)
    ok = small.feasible[:, 0]
    assert np.all(big.earliest_time[ok, 0] <= small.earliest_time[ok, 0])


def _box_at(t, q0, speed, delay=0.0):
    s = speed * max(t - delay, 0.0)
    return np.maximum(ARM.q_min, q0 - s), np.minimum(ARM.q_max, q0 + s)


def test_a_drag_ball_is_bounded_along_its_own_path():
    from ballcatch.throws.drag import drag_time_at_height, drag_trajectory

    grid = landing_grid()
    free = feasibility(ARM, grid.p0, grid.v, STANDARD_POSE[None], ARM.max_speed[None])
    cfg = SimConfig(arm=ARM, drag="tennis")
    dragged = feasibility(ARM, grid.p0, grid.v, STANDARD_POSE[None], ARM.max_speed[None],
                          config=cfg)
    # The drag ball lands earlier (same release) and elsewhere: the bound changes.
    t_end, _, ok = drag_time_at_height(grid.p0, grid.v, 0.0, cfg.drag, t_max=cfg.t_max)
    np.testing.assert_allclose(dragged.end_time[ok], t_end[ok])
    assert np.all(dragged.end_time < free.end_time)
    both = free.feasible[:, 0] & dragged.feasible[:, 0]
    differs = (free.feasible[:, 0] != dragged.feasible[:, 0]).sum() \
        + (free.earliest_time[both, 0] != dragged.earliest_time[both, 0]).sum()
    assert differs > 20
    # Independently: at the earliest time the dragged ball (RK4 path, not the parabola)
    # is within R of the reach box, one step earlier it is not.
    R = cfg.capture_radius
    for i in np.flatnonzero(dragged.feasible[:, 0])[::7]:
        t = float(dragged.earliest_time[i, 0])
        ts = np.array([t - 1e-3, t]) if t > 0 else np.array([t])
        pos, _ = drag_trajectory(grid.p0[i][None], grid.v[i][None], ts, "tennis")
        d = [float(min_distance_to_box(ARM, pos[k, 0], *_box_at(tk, STANDARD_POSE,
                                                               ARM.max_speed)))
             for k, tk in enumerate(ts)]
        assert d[-1] <= R + 1e-9
        if len(d) == 2:
            assert d[0] > R


def test_a_start_delay_shifts_the_reach_box():
    grid = landing_grid()
    q0 = np.stack([STANDARD_POSE] * 3)
    speeds = np.stack([ARM.max_speed] * 3)
    f = feasibility(ARM, grid.p0, grid.v, q0, speeds, start_delay=np.array([0.0, 0.067, 0.2]))
    for c in (1, 2):  # a later start never helps: later earliest times, fewer throws
        assert np.all(f.feasible[:, c - 1] | ~f.feasible[:, c])
        ok = f.feasible[:, c]
        assert np.all(f.earliest_time[ok, c] >= f.earliest_time[ok, c - 1])
        assert np.any(f.earliest_time[ok, c] > f.earliest_time[ok, c - 1])
    assert f.feasible[:, 2].sum() < f.feasible[:, 0].sum()
    # Hand check: the joints may only move after the delay.
    R = SimConfig().capture_radius
    for i in np.flatnonzero(f.feasible[:, 2])[::9]:
        t = float(f.earliest_time[i, 2])
        p = position(grid.p0[i], grid.v[i], np.array([t, t - 1e-3]))
        d = [float(min_distance_to_box(ARM, p[k], *_box_at(tk, STANDARD_POSE, speeds[2], 0.2)))
             for k, tk in enumerate((t, t - 1e-3))]
        assert d[0] <= R + 1e-9 and d[1] > R
    with pytest.raises(ValueError, match="start_delay"):
        feasibility(ARM, grid.p0, grid.v, q0, speeds, start_delay=-1.0)
