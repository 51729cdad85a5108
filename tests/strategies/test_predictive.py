"""Predictive strategies: catch points against independent computations."""

import numpy as np
import pytest

from ballcatch.estimation import LeastSquares
from ballcatch.robot import CYTON_3DOF, STANDARD_POSE, forward, in_workspace_sphere
from ballcatch.strategies import ArmState, Status, make_strategy
from ballcatch.throws import G, landing_grid, position

ARM = CYTON_3DOF


def _prediction(ts, n_frames=6, rate=30.0):
    est = LeastSquares()
    est.reset(len(ts))
    for k in range(n_frames):
        t = np.full(len(ts), k / rate)
        est.update(t, position(ts.p0, ts.v, t), np.ones(len(ts), bool))
    return est.prediction(), (n_frames - 1) / rate


def test_fixed_height_point_is_the_descending_crossing():
    ts = landing_grid()
    pred, t_now = _prediction(ts)
    h = 0.1773
    strat = make_strategy("fixed-height", "at-once", height=h)
    ee = np.broadcast_to(forward(ARM, STANDARD_POSE), (315, 3))
    strat.reset(315, ARM, 30.0, ee)
    tgt = strat.target(pred, ArmState(q=np.broadcast_to(STANDARD_POSE, (315, 3)), ee=ee), t_now)
    # Truth: z0 + vz t - g t²/2 = h, later root, at the true ball path.
    vz, z0 = ts.v[:, 2], ts.p0[:, 2]
    t_cross = (vz + np.sqrt(vz**2 + 2 * G * (z0 - h))) / G
    truth = position(ts.p0, ts.v, t_cross)
    inside = in_workspace_sphere(ARM, truth)
    assert inside.sum() > 20 and (~inside).sum() > 20
    np.testing.assert_array_equal(tgt.has_catch_point, inside)
    np.testing.assert_allclose(tgt.catch_point[inside], truth[inside], atol=1e-9)
    np.testing.assert_allclose(tgt.catch_time[inside], t_cross[inside], atol=1e-9)
    assert np.all(tgt.status[~inside] == Status.UNREACHABLE)
    assert np.all(tgt.status[inside] == Status.MOVE)


def test_closest_point_matches_dense_search():
    ts = landing_grid()
    pred, t_now = _prediction(ts)
    strat = make_strategy("closest-point", "at-once", samples=400)
    rng = np.random.default_rng(0)
    q = STANDARD_POSE + rng.normal(0, 0.2, (315, 3))
    ee = forward(ARM, q)
    strat.reset(315, ARM, 30.0, ee)
    tgt = strat.target(pred, ArmState(q=q, ee=ee), t_now)
    # Independent dense search on the true path at 0.1 ms.
    tt = np.arange(t_now, 1.0, 1e-4)
    path = position(ts.p0[:, None], ts.v[:, None], tt[None, :])  # (315, T, 3)
    inside = in_workspace_sphere(ARM, path) & (path[..., 2] >= 0)
    d = np.where(inside, np.linalg.norm(path - ee[:, None], axis=-1), np.inf)
    best = d.min(axis=1)
    has = np.isfinite(best)
    np.testing.assert_array_equal(tgt.has_catch_point, has)
    got = np.linalg.norm(tgt.catch_point - ee, axis=1)
    # 400 samples over the slab: within one sample spacing (ball ~6 m/s * 0.7 ms) of
    # optimal; the dense reference itself is only good to its 0.1 ms spacing (0.7 mm).
    assert np.all(got[has] >= best[has] - 1e-3)
    assert np.all(got[has] <= best[has] + 0.005)
    assert np.all(in_workspace_sphere(ARM, tgt.catch_point[has]))


def test_wait_mode_holds_until_stable_then_moves():
    ts = landing_grid().subset([150])
    strat = make_strategy("closest-point", "wait", stable_window=3)
    ee = forward(ARM, STANDARD_POSE)[None]
    strat.reset(1, ARM, 30.0, ee)
    est = LeastSquares()
    est.reset(1)
    statuses = []
    for k in range(12):
        t = np.array([k / 30])
        est.update(t, position(ts.p0, ts.v, t), np.array([True]))
        statuses.append(int(strat.target(est.prediction(), ArmState(STANDARD_POSE[None], ee),
                                         k / 30).status[0]))
    # No prediction for 2 frames, then the catch point exists; noise-free it is
    # identical each frame, so it is stable after 3 frames with one.
    first = statuses.index(Status.WAITING)
    assert statuses[:first] == [Status.NO_PREDICTION] * first
    assert statuses[first:first + 2] == [Status.WAITING] * 2
    assert statuses[first + 2] == Status.MOVE


def test_keep_previous_target_under_threshold():
    ts = landing_grid().subset([150])
    pred, t_now = _prediction(ts)
    strat = make_strategy("fixed-height", "at-once", height=0.3, keep_threshold=0.05)
    ee = forward(ARM, STANDARD_POSE)[None]
    strat.reset(1, ARM, 30.0, ee)
    first = strat.target(pred, ArmState(STANDARD_POSE[None], ee), t_now).point.copy()
    shifted = type(pred)(coef=pred.coef + np.array([0.02, 0, 0])[:, None] * [1, 0, 0],
                         t_ref=pred.t_ref, ok=pred.ok)
    second = strat.target(shifted, ArmState(STANDARD_POSE[None], ee), t_now)
    np.testing.assert_array_equal(second.point, first)  # moved 2 cm < 5 cm: keep
    assert np.linalg.norm(second.catch_point - first) == pytest.approx(0.02, abs=1e-9)


def test_unknown_names():
    with pytest.raises(ValueError, match="valid: fixed-height, closest-point"):
        make_strategy("magic")
    with pytest.raises(ValueError, match="valid: wait, at-once"):
        make_strategy("closest-point", "later")
