"""Chi-square gating: thresholds, and gross outliers (1 m off) rejected by every estimator."""

import numpy as np
import pytest

from ballcatch.estimation import Gated, LeastSquares, make_estimator
from ballcatch.estimation.gating import DEFAULT_GATE, GateThreshold, gate_probability
from ballcatch.strategies.predictive import STUDY_HEIGHT
from ballcatch.throws import landing_grid, position, time_at_height
from ballcatch.throws.drag import drag_time_at_height, drag_trajectory


def test_thresholds_against_tables():
    thr = GateThreshold(0.999)
    assert thr() == pytest.approx(16.266, abs=1e-3)  # chi-square(3) 99.9 % quantile
    # 3 F(3, nu) 99.9 % quantiles: F = 12.553 (nu = 10), 7.054 (nu = 30); inf below 1 dof.
    np.testing.assert_allclose(thr(np.array([10.0, 30.0, 10.7])),
                               [3 * 12.553, 3 * 7.054, 3 * 12.553], rtol=2e-4)
    assert np.isinf(thr(np.array([0.0]))[0]) and thr(np.array([1e6]))[0] == thr()
    assert GateThreshold(0.95)() == pytest.approx(7.815, abs=1e-3)


def test_gate_option():
    assert gate_probability(None) is None and gate_probability(False) is None
    assert gate_probability(True) == DEFAULT_GATE == 0.9999
    assert gate_probability(0.99) == 0.99
    for bad in (0.0, 1.0, "x", 1.5):
        with pytest.raises(ValueError, match="gate"):
            gate_probability(bad)
    with pytest.raises(ValueError, match="sigma"):
        Gated(LeastSquares(), sigma=0.0)
    with pytest.raises(ValueError, match="probability"):
        Gated(LeastSquares(), gate=None)


def _outlier_case(drag, rate=30, duration=0.5, noise=0.01, share=0.1, seed=41):
    """315 grid throws; ``share`` of the frames from the 5th on replaced by points 1 m off."""
    ts = landing_grid()
    n = len(ts)
    t = np.arange(0, duration + 1e-9, 1 / rate)
    rng = np.random.default_rng(seed)
    if drag:
        truth, _ = drag_trajectory(ts.p0, ts.v, t, "tennis")
        t_c, p_c, _ = drag_time_at_height(ts.p0, ts.v, STUDY_HEIGHT, "tennis")
    else:
        truth = position(ts.p0[None], ts.v[None], np.broadcast_to(t[:, None], (len(t), n)))
        t_c, _ = time_at_height(ts.p0, ts.v, STUDY_HEIGHT)
        p_c = position(ts.p0, ts.v, t_c)
    clean = truth + rng.normal(0, noise, truth.shape)
    out = rng.random((len(t), n)) < share
    out[:4] = False  # the gate cannot judge the samples of the first fit
    d = rng.normal(size=truth.shape)
    dirty = np.where(out[..., None], clean + d / np.linalg.norm(d, axis=-1, keepdims=True), clean)
    return t, clean, dirty, out, t_c, p_c


def _run(name, t, meas, t_c, p_c):
    est = make_estimator(name)
    n = meas.shape[1]
    est.reset(n)
    for k in range(len(t)):
        est.update(np.full(n, t[k]), meas[k], np.ones(n, bool))
    err = np.mean(np.linalg.norm(est.prediction().positions(t_c) - p_c, axis=1))
    return err, getattr(est, "n_gated", np.zeros(n, np.int64))


@pytest.mark.parametrize("plain, gated, drag", [
    ("ls", "ls+gate", False), ("ls-g", "ls-g+gate", False), ("rls", "rls+gate", False),
    ("kf", "kf+gate", False), ("ekf-drag", "ekf-drag+gate", True),
    ("ekf-drag-k", "ekf-drag-k+gate", True),
])
def test_gross_outliers_are_gated(plain, gated, drag):
    t, clean, dirty, out, t_c, p_c = _outlier_case(drag)
    e_clean, _ = _run(plain, t, clean, t_c, p_c)
    e_dirty, _ = _run(plain, t, dirty, t_c, p_c)
    e_gated, n_gated = _run(gated, t, dirty, t_c, p_c)
    e_gated_clean, n_false = _run(gated, t, clean, t_c, p_c)
    assert e_dirty > 3 * e_clean  # ungated: ruined by the outliers
    assert e_gated < 1.3 * e_clean  # gated: close to the clean fit
    assert e_gated_clean < 1.1 * e_clean
    n_out = out.sum()
    assert n_out <= n_gated.sum() <= n_out + 0.01 * out.size
    assert n_false.sum() <= 0.01 * out.size  # good samples lost: about 0.01 %


def test_gated_wrapper_counts_and_delegates():
    t, clean, dirty, out, t_c, p_c = _outlier_case(False, share=0.2)
    est = Gated(LeastSquares(), sigma=0.01)
    n = clean.shape[1]
    est.reset(n)
    bad = np.zeros(n, bool)
    bad[:5] = True
    for k in range(len(t)):
        meas = dirty[k].copy()
        if k == 8:
            meas[bad] = np.nan  # non-finite: rejected by the inner estimator, not gated
        est.update(np.full(n, t[k]), meas, np.ones(n, bool))
    assert np.all(est.n_rejected == bad)
    assert np.all(est.n_samples + est.n_gated + est.n_rejected == len(t))
    # Every outlier gated (known sigma: chi-square gate); a few good samples too (0.01 %).
    n_out = out[:, ~bad].sum(axis=0)
    assert np.all(est.n_gated[~bad] >= n_out)
    assert (est.n_gated[~bad] - n_out).sum() <= 0.005 * out.size
