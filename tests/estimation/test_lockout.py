"""Gating that cannot lock out: the release-phase reproduction of issue 13."""

import numpy as np
import pytest

from ballcatch.estimation import make_estimator

GATED = ("ls+gate", "ls-g+gate", "rls+gate", "kf+gate", "ekf-drag+gate", "ekf-drag-k+gate",
         "ekf-drag-adapt+gate")


def _release_throw(seed, rate=60.0, n=31, noise=0.001, lag=0.10):
    """A drag-free throw whose first 6 frames lag the free path by ``lag`` -> 0 m."""
    rng = np.random.default_rng(seed)
    t = 1.7e9 + np.arange(n) / rate
    tau = t - t[0]
    p0, v = np.array([0.0, 3.0, 1.2]), np.array([0.3, -5.0, 3.0])
    truth = p0 + v * tau[:, None] + 0.5 * np.array([0.0, 0.0, -9.81]) * tau[:, None] ** 2
    meas = truth + rng.normal(0.0, noise, truth.shape)
    meas -= (lag * np.clip(1.0 - np.arange(n) / 6.0, 0.0, None))[:, None] * v / np.linalg.norm(v)
    return t, meas, p0, v


def _final_error(est, t, meas, p0, v, ahead=0.3):
    est.reset(1)
    for k in range(len(t)):
        est.update(t[k:k + 1], meas[k:k + 1], np.array([True]))
    tq = t[-1] + ahead
    tau = tq - t[0]
    want = p0 + v * tau + 0.5 * np.array([0.0, 0.0, -9.81]) * tau**2
    return float(np.linalg.norm(est.prediction().positions(np.array([tq]))[0] - want))


def test_the_old_gate_locks_out():
    # Without restarts the 4-sample start on the release phase gates 24 of the 31 samples
    # (the old gate probability 0.999; 23 with today's 0.9999).
    t, meas, p0, v = _release_throw(0)
    est = make_estimator("kf+gate", restart_after=None, gate=0.999)
    err = _final_error(est, t, meas, p0, v)
    assert est.n_gated[0] == 24
    wider = make_estimator("kf+gate", restart_after=None)
    assert _final_error(wider, t, meas, p0, v) > 0.3 and wider.n_gated[0] == 23
    assert err > 0.3  # metres off; kf alone: ~1 mm
    assert _final_error(make_estimator("kf"), t, meas, p0, v) < 0.01  # 0.3 s ahead: ~5 mm


@pytest.mark.parametrize("name", GATED)
def test_gated_within_ten_percent_of_ungated(name):
    plain = name[: -len("+gate")]
    e_gate, e_plain = [], []
    for seed in range(8):
        t, meas, p0, v = _release_throw(seed)
        est = make_estimator(name)
        e_gate.append(_final_error(est, t, meas, p0, v))
        e_plain.append(_final_error(make_estimator(plain), t, meas, p0, v))
        # never locked out: the flight restarted, or its gate let the samples in (a
        # lock-out gates 23-24 of the 31)
        assert est.n_restarts[0] >= 1 or est.n_gated[0] <= 6, (seed, est.n_gated[0])
    assert np.mean(e_gate) <= 1.1 * np.mean(e_plain) + 1e-4


def test_restart_validation():
    with pytest.raises(ValueError, match="restart_after"):
        make_estimator("kf+gate", restart_after=1)
    with pytest.raises(ValueError, match="restart_after"):
        make_estimator("kf+gate", restart_after=2.5)
