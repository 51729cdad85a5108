"""Every registered estimator: batch == loop of single trials, the interface's invariants."""

import numpy as np
import pytest

from ballcatch.estimation import ESTIMATORS, make_estimator
from ballcatch.throws import landing_grid
from ballcatch.throws.drag import drag_time_at_height, drag_trajectory

NAMES = sorted(ESTIMATORS)


def _data(n=5, rate=30, duration=0.45, seed=51):
    ts = landing_grid().subset(np.linspace(0, 314, n).astype(int))
    t = np.arange(0, duration + 1e-9, 1 / rate)
    truth, _ = drag_trajectory(ts.p0, ts.v, t, "tennis")
    rng = np.random.default_rng(seed)
    meas = truth + rng.normal(0, 0.02, truth.shape)
    valid = rng.random(meas.shape[:2]) > 0.15
    meas[6, 1] = np.nan  # a non-finite measurement
    meas[9, 2] += [0.0, 1.0, 0.0]  # a gross outlier
    valid[6, 1] = valid[9, 2] = True
    valid[:, 4] = False  # a trial that never sees the ball
    return t, meas, valid


def _fields(est, pred):
    return {"coef": pred.coef, "cov": pred.cov, "t_ref": pred.t_ref, "ok": pred.ok,
            "n_samples": est.n_samples, "n_rejected": est.n_rejected,
            "n_gated": getattr(est, "n_gated", np.zeros_like(est.n_samples))}


@pytest.mark.parametrize("name", NAMES)
def test_batch_equals_loop(name):
    t, meas, valid = _data()
    n = meas.shape[1]
    batch = make_estimator(name)
    batch.reset(n)
    singles = [make_estimator(name) for _ in range(n)]
    for s in singles:
        s.reset(1)
    for k in range(len(t)):
        batch.update(np.full(n, t[k]), meas[k], valid[k])
        for i, s in enumerate(singles):
            s.update(np.full(1, t[k]), meas[k, i:i + 1], valid[k, i:i + 1])
        if k % 4 == 3 or k == len(t) - 1:
            got = _fields(batch, batch.prediction())
            for i, s in enumerate(singles):
                want = _fields(s, s.prediction())
                for key, val in got.items():
                    np.testing.assert_allclose(val[i], want[key][0], rtol=1e-12, atol=1e-15,
                                               err_msg=f"{name}: {key} of trial {i} at frame {k}")


@pytest.mark.parametrize("name", NAMES)
def test_interface_invariants(name):
    t, meas, valid = _data()
    n = meas.shape[1]
    est = make_estimator(name)
    assert est.name == name
    est.reset(n)
    pred = est.prediction()
    assert not pred.ok.any() and np.all(pred.coef == 0)  # nothing seen yet
    for k in range(len(t)):
        est.update(np.full(n, t[k]), meas[k], valid[k])
    pred = est.prediction()
    assert pred.coef.shape == (n, 3, 3) and pred.cov.shape == (n, 3, 3, 3)
    assert pred.t_ref.shape == pred.ok.shape == (n,)
    assert all(np.all(np.isfinite(a)) for a in (pred.coef, pred.cov, pred.t_ref))
    assert pred.ok.tolist() == [True, True, True, True, False]
    assert np.all(pred.coef[4] == 0) and np.all(pred.cov[4] == 0)
    assert est.n_rejected.tolist() == [0, 1, 0, 0, 0]
    gated = getattr(est, "n_gated", np.zeros(n, np.int64))
    assert np.all(est.n_samples + est.n_rejected + gated == valid.sum(axis=0))
    # Covariances are symmetric positive semi-definite per axis.
    np.testing.assert_allclose(pred.cov, np.swapaxes(pred.cov, -1, -2), atol=1e-15)
    assert np.all(np.linalg.eigvalsh(pred.cov[:4]) > -1e-12)
    std = pred.position_std(np.full(n, 0.8))
    assert np.all(std[:4] > 0) and np.all(std[4] == 0)
    if name.endswith("+gate"):
        assert gated[2] >= 1  # the 1 m outlier
    # reset forgets.
    est.reset(2)
    assert est.n_samples.tolist() == [0, 0] and not est.prediction().ok.any()


@pytest.mark.parametrize("rate, noise", [(30, 0.025), (120, 0.01)])
@pytest.mark.parametrize("name", NAMES)
def test_landing_error_shrinks_with_samples(name, rate, noise):
    # Issue 8 acceptance: seeded noisy grid throws; drag-aware estimators see dragged balls
    # of their preset, the others drag-free ones. Mean error at the true landing time.
    ts = landing_grid().subset(np.arange(0, 315, 3))
    n = len(ts)
    t = np.arange(0, 0.6 + 1e-9, 1 / rate)
    ball = ("foam" if "foam" in name else "tennis") if name.startswith("ekf-drag") else 0.0
    truth, _ = drag_trajectory(ts.p0, ts.v, t, ball)
    t_land, p_land, ok = drag_time_at_height(ts.p0, ts.v, 0.0, ball)
    assert ok.all()
    meas = truth + np.random.default_rng(52).normal(0, noise, truth.shape)
    est = make_estimator(name)
    est.reset(n)
    errs = []
    for k in range(len(t)):
        est.update(np.full(n, t[k]), meas[k], np.ones(n, bool))
        if k + 1 in (int(0.2 * rate), int(0.4 * rate), int(0.6 * rate)):
            pos = est.prediction().positions(t_land)
            errs.append(np.mean(np.linalg.norm(pos - p_land, axis=1)))
    assert errs[0] > errs[1] > errs[2]
