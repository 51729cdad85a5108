"""The constant-gravity Kalman filter against batch g-known least squares."""

import numpy as np
import pytest

from ballcatch.estimation import KalmanFilter, LeastSquares, make_estimator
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


@pytest.mark.parametrize("rate", [30, 120])
def test_noise_free_agrees_with_batch_least_squares(rate):
    ts, t, truth = _throws(rate, 0.4, 0.0, seed=0)
    kf = _feed(KalmanFilter(), t, truth)  # default process noise, sigma from residuals (floored)
    ls = _feed(LeastSquares(g_known=True), t, truth)
    later = np.full(len(ts), 1.0)
    np.testing.assert_allclose(kf.positions(later), ls.positions(later), atol=1e-9)
    np.testing.assert_allclose(kf.positions(later), ts.landing, atol=1e-9)
    np.testing.assert_allclose(kf.t_ref, t[-1])  # the state refers to the latest time
    np.testing.assert_allclose(kf.coef[:, 2, 2], -G / 2)


def test_without_process_noise_it_is_batch_least_squares():
    # q = 0, sigma known: the filter equals the batch g-known fit of all samples, and its
    # covariance is sigma² (AᵀA)⁻¹ mapped to the state time.
    sigma = 0.02
    ts, t, meas = _throws(30, 0.5, sigma, seed=21)
    valid = np.random.default_rng(22).random(meas.shape[:2]) > 0.15
    kf = _feed(KalmanFilter(sigma=sigma, process_noise=0.0), t, meas, valid)
    ls = _feed(LeastSquares(g_known=True), t, meas, valid)
    at = np.full(len(ts), 0.95)
    np.testing.assert_allclose(kf.positions(at), ls.positions(at), atol=1e-10)
    np.testing.assert_allclose(kf.velocities(at), ls.velocities(at), atol=1e-9)
    for i in (5, 160):
        tk = t[valid[:, i]]
        A = np.stack((np.ones_like(tk), tk - t[-1]), -1)  # line about the state time
        cov = sigma**2 * np.linalg.inv(A.T @ A)
        for axis in range(3):
            np.testing.assert_allclose(kf.cov[i, axis, :2, :2], cov, rtol=1e-9)
        assert np.all(kf.cov[i, :, 2, :] == 0)


def test_covariance_matches_monte_carlo():
    ts = landing_grid().subset([157])
    n = 3000
    t = np.arange(0, 0.4, 1 / 30)
    truth = position(ts.p0, ts.v, t)
    meas = truth[:, None, :] + np.random.default_rng(23).normal(0, 0.015, (len(t), n, 3))
    pred = _feed(KalmanFilter(process_noise=0.0), t, meas)  # sigma estimated at the start
    at = np.full(n, 0.9)
    spread = pred.positions(at).std(axis=0)
    model = np.median(pred.position_std(at), axis=0)
    np.testing.assert_allclose(model, spread, rtol=0.1)


# (30 Hz, 0.025 m) and (120 Hz, 0.01 m) run for every estimator in test_estimator_registry.py.
@pytest.mark.parametrize("rate, noise", [(30, 0.01), (120, 0.025)])
@pytest.mark.parametrize("name", ["kf", "kf+gate"])
def test_landing_error_shrinks_with_samples(name, rate, noise):
    ts, t, meas = _throws(rate, 0.6, noise, seed=24)
    est = make_estimator(name)
    est.reset(len(ts))
    errs = []
    for k in range(len(t)):
        est.update(np.full(len(ts), t[k]), meas[k], np.ones(len(ts), bool))
        if k + 1 in (int(0.2 * rate), int(0.4 * rate), int(0.6 * rate)):
            pos = est.prediction().positions(np.ones(len(ts)))
            errs.append(np.mean(np.linalg.norm(pos - ts.landing, axis=1)))
    assert errs[0] > errs[1] > errs[2]


def test_invalid_frames_advance_time_and_out_of_order_is_rejected():
    ts, t, truth = _throws(30, 0.3, 0.0, seed=0)
    kf = KalmanFilter(sigma=0.01)
    kf.reset(len(ts))
    for k in range(5):
        kf.update(np.full(len(ts), t[k]), truth[k], np.ones(len(ts), bool))
    pred = kf.prediction()
    kf.update(np.full(len(ts), 0.5), np.full((len(ts), 3), np.nan), np.zeros(len(ts), bool))
    later = kf.prediction()
    assert np.all(later.t_ref == 0.5) and kf.n_rejected.sum() == 0
    at = np.full(len(ts), 0.8)
    np.testing.assert_allclose(later.positions(at), pred.positions(at), atol=1e-12)
    assert np.all(later.position_std(at) >= pred.position_std(at))  # process noise grew P
    kf.update(np.full(len(ts), 0.4), truth[5], np.ones(len(ts), bool))  # older than the state
    assert np.all(kf.n_rejected == 1) and np.all(kf.n_samples == 5)


def test_start_needs_min_samples():
    est = KalmanFilter(min_samples=5)
    ts, t, truth = _throws(30, 0.3, 0.0, seed=0)
    est.reset(len(ts))
    for k in range(4):
        est.update(np.full(len(ts), t[k]), truth[k], np.ones(len(ts), bool))
    assert not est.prediction().ok.any()
    est.update(np.full(len(ts), t[4]), truth[4], np.ones(len(ts), bool))
    assert est.prediction().ok.all()


@pytest.mark.parametrize("kwargs, match", [
    ({"sigma": 0.0}, "sigma"), ({"process_noise": -1.0}, "process noise"),
    ({"min_samples": 2}, "min_samples"), ({"gate": 0.0}, "gate"),
])
def test_validation(kwargs, match):
    with pytest.raises(ValueError, match=match):
        KalmanFilter(**kwargs)
