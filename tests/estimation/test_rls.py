"""Recursive least squares: batch least squares (lambda = 1), weighted lstsq (lambda < 1)."""

import numpy as np
import pytest

from ballcatch.estimation import LeastSquares, RecursiveLeastSquares
from ballcatch.throws import G, landing_grid, position


def _throws(rate, duration, noise, seed):
    ts = landing_grid()
    t = np.arange(0, duration + 1e-9, 1 / rate)
    truth = position(ts.p0[None], ts.v[None], np.broadcast_to(t[:, None], (len(t), len(ts))))
    rng = np.random.default_rng(seed)
    return ts, t, truth + rng.normal(0, noise, truth.shape)


def _feed(est, t, meas, valid=None):
    n = meas.shape[1]
    est.reset(n)
    for k in range(len(t)):
        est.update(np.full(n, t[k]), meas[k], np.ones(n, bool) if valid is None else valid[k])
    return est.prediction()


@pytest.mark.parametrize("g_known", [False, True])
def test_lambda_one_equals_batch_least_squares(g_known):
    ts, t, meas = _throws(120, 0.5, 0.02, seed=11)
    valid = np.random.default_rng(12).random(meas.shape[:2]) > 0.1  # dropped frames
    a = _feed(LeastSquares(g_known=g_known), t, meas, valid)
    b = _feed(RecursiveLeastSquares(g_known=g_known), t, meas, valid)
    assert a.ok.all() and b.ok.all()
    np.testing.assert_allclose(b.coef, a.coef, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(b.t_ref, a.t_ref, atol=0)
    np.testing.assert_allclose(b.cov, a.cov, rtol=1e-7, atol=1e-15)
    at = np.ones(len(ts))
    np.testing.assert_allclose(b.positions(at), a.positions(at), atol=1e-9)


def test_forgetting_equals_exponentially_weighted_lstsq():
    lam = 0.93
    ts, t, meas = _throws(30, 0.6, 0.02, seed=13)
    pred = _feed(RecursiveLeastSquares(forgetting=lam), t, meas)
    w = np.sqrt(lam ** np.arange(len(t))[::-1])  # newest sample weight 1
    for i in (0, 123, 314):
        for axis, deg in ((0, 1), (1, 1), (2, 2)):
            A = np.vander(t - t[0], deg + 1, increasing=True)
            ref = np.linalg.lstsq(A * w[:, None], meas[:, i, axis] * w, rcond=None)[0]
            np.testing.assert_allclose(pred.coef[i, axis, : deg + 1], ref, rtol=1e-8, atol=1e-10)
    # Forgetting follows a curving path better: a constant decelerating y (like drag).
    t2 = np.arange(0, 0.8, 1 / 120)
    p = np.stack((0 * t2, 4 - 5 * t2 + 0.4 * t2**2, 1 + 3 * t2 - G / 2 * t2**2), -1)[:, None]
    e_ls = _feed(LeastSquares(), t2, p).positions(np.array([0.9]))[0, 1] - (4 - 4.5 + 0.4 * 0.81)
    e_f = _feed(RecursiveLeastSquares(forgetting=0.95), t2, p).positions(np.array([0.9]))[0, 1] - (
        4 - 4.5 + 0.4 * 0.81)
    assert abs(e_f) < 0.6 * abs(e_ls)


def test_nonfinite_and_min_samples():
    est = RecursiveLeastSquares(min_samples=4)
    est.reset(2)
    p = np.array([[0, 4, 1.0], [np.nan, 4, 1.0]])
    for k in range(3):
        est.update(np.full(2, k / 30), p + [0, -0.1 * k, 0], np.ones(2, bool))
    assert not est.prediction().ok.any()
    est.update(np.full(2, 3 / 30), p + [0, -0.3, 0], np.ones(2, bool))
    pred = est.prediction()
    assert pred.ok.tolist() == [True, False]
    assert est.n_samples.tolist() == [4, 0] and est.n_rejected.tolist() == [0, 4]
    np.testing.assert_allclose(pred.coef[0, 1, :2], [4, -3.0], atol=1e-12)
    assert np.all(pred.coef[1] == 0) and np.all(np.isfinite(pred.cov))


@pytest.mark.parametrize("kwargs, match", [
    ({"forgetting": 1.5}, "forgetting"), ({"forgetting": 0.0}, "forgetting"),
    ({"min_samples": 2}, "min_samples"), ({"gate": 2.0}, "gate"),
])
def test_validation(kwargs, match):
    with pytest.raises(ValueError, match=match):
        RecursiveLeastSquares(**kwargs)
