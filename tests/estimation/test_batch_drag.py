"""The regular-clock model (estimation.clock) and the windowed batch fit (batch-drag)."""

import numpy as np
import pytest

from ballcatch.estimation import make_estimator
from ballcatch.estimation.batch_drag import BatchDragFit
from ballcatch.estimation.clock import (
    capture_offsets,
    capture_times,
    capture_times_1d,
    nan_quantile_rows,
)
from ballcatch.estimation.flights import fit_flight
from ballcatch.throws.drag import BALLS, rk4_step
from ballcatch.throws.hand import HandThrow

KT = BALLS["tennis"].k


def _stamps(rng, rate=230.0, n=150, jitter=1e-3, loss=0.02, clock=1.7e9):
    """Capture instants (regular clock, frames lost) and their receive stamps (+ delay)."""
    cap = np.arange(n) / rate
    cap = cap[rng.random(n) >= loss]
    stamp = cap + np.abs(rng.normal(0.0, jitter, cap.size))
    return cap, clock + np.maximum.accumulate(stamp)


def test_clock_recovers_capture_times():
    rng = np.random.default_rng(11)
    errs, raw = [], []
    for rate in (120.0, 180.0, 250.0):
        for _ in range(4):
            cap, st = _stamps(rng, rate=rate)
            rel, first, regular = capture_offsets(st[None])
            assert regular[0]
            e = rel[0] + (first[0] - 1.7e9) - cap  # capture times up to one constant
            errs.append(e - np.median(e))
            r = st - 1.7e9 - cap
            raw.append(r - np.median(r))
    errs, raw = np.concatenate(errs), np.concatenate(raw)
    # delays of 1 ms scale: the raw stamps are off by > 0.3 ms in about half the samples
    assert np.mean(np.abs(raw) > 3e-4) > 0.4
    assert np.median(np.abs(errs)) < 5e-5 and np.mean(np.abs(errs) < 5e-4) > 0.98
    # the lower envelope: the recovered times are the capture instants + a small offset
    cap, st = _stamps(np.random.default_rng(3))
    out = capture_times_1d(st) - 1.7e9
    assert 0.0 <= np.median(out - cap) < 3e-4


def test_clock_falls_back_to_raw_stamps():
    for seed in range(5):
        rng = np.random.default_rng(seed)
        st = 100.0 + np.cumsum(rng.uniform(0.01, 0.05, 40))  # no regular clock behind these
        out, regular = capture_times(st[None])
        assert not regular[0]
        np.testing.assert_array_equal(out[0], st)
    short, reg = capture_times(st[None, :4])
    assert not reg[0] and np.array_equal(short[0], st[:4])
    with pytest.raises(ValueError, match="stamps"):
        capture_times(st)


def _flight(rng, k, pre=0.0, rate=200.0, dur=0.6, noise=0.0015, jitter=0.0):
    v = np.array([0.5, -5.6, 3.4])
    throw = HandThrow(t_r=0.0, p_r=np.array([0.1, 2.4, 1.5]), v_r=v,
                      gravity=np.array([0.0, 0.0, -9.81]), k=k)
    cap = -pre + np.arange(int((pre + dur) * rate)) / rate
    truth = throw.ball(cap)
    stamp = 1.7e9 + cap + np.abs(rng.normal(0.0, jitter, cap.size))
    return np.maximum.accumulate(stamp), truth + rng.normal(0.0, noise, truth.shape), throw


def _error(t, p, throw, cut, **params):
    """Error (m) 0.4 s after the cut of the prediction from the samples up to the cut."""
    pred = fit_flight(t, p, "batch-drag", until=t[0] + cut, **params)
    tq = t[0] + cut + 0.4
    truth = throw.ball(np.array([tq - 1.7e9]))[0]
    return float(np.linalg.norm(pred.positions(np.array([tq]))[0] - truth))


def test_noise_free_flight_recovers_k_and_the_path():
    rng = np.random.default_rng(0)
    k = 1.6 * KT
    t, p, throw = _flight(rng, k, noise=0.0)
    est = BatchDragFit(sigma=1e-3)
    est.reset(1)
    for j in range(int(0.3 * 200)):
        est.update(t[j:j + 1], p[j:j + 1], np.array([True]))
    assert est.k[0] == pytest.approx(k, rel=1e-3)
    assert _error(t, p, throw, 0.3, sigma=1e-3) < 3e-3  # quadratic prediction over the window


def test_release_phase_and_jitter_are_handled():
    """The hand's push (0.06 s) and 1 ms receive delays: trimming and the clock model cut the
    error; measured over 6 seeded flights (each correction alone is tested)."""
    full, no_trim, no_clock = [], [], []
    for seed in range(6):
        rng = np.random.default_rng(100 + seed)
        t, p, throw = _flight(rng, 2.0 * KT, pre=0.06, jitter=1e-3)
        full.append(_error(t, p, throw, 0.25))
        no_trim.append(_error(t, p, throw, 0.25, trim_span=0.0))
        no_clock.append(_error(t, p, throw, 0.25, clock=False))
    assert np.median(full) < 0.03
    assert np.median(no_trim) > 2 * np.median(full)
    assert np.median(no_clock) > np.median(full)


def test_registry_and_bad_parameters():
    est = make_estimator("batch-drag", k=0.03, k_log_std=0.5, window=32)
    assert isinstance(est, BatchDragFit) and est.k_prior == 0.03 and est.window == 32
    for bad in ({"k": 0.0}, {"k_log_std": -1.0}, {"window": 4}, {"iterations": 0},
                {"sigma": 0.0}, {"trim_span": -0.1}, {"min_samples": 200}, {"every": 0},
                {"trim_margin": -1.0}):
        with pytest.raises(ValueError):
            make_estimator("batch-drag", **bad)
    with pytest.raises(ValueError, match="batch-drag"):
        make_estimator("batch-drag", nonsense=1)


def test_artefact_flights_reach_the_issue_target():
    """Artefact flights other than the benchmark's (seed 5, not 1), each fed in its own frame
    with its true gravity vector: the error at the last sample after 0.25 s meets issue 13's
    median target (<= 0.03 m; measured 0.028) and has p90 <= 0.08 m (measured 0.073: this
    seed's tail is above the benchmark's 0.054, docs/real_flights.md)."""
    from ballcatch.estimation.flights import predictions_at
    from ballcatch.throws.artefacts import artefact_flights

    a = artefact_flights(24, seed=5)
    m = np.sum(np.isfinite(a.t), axis=1)
    last = a.t[np.arange(24), m - 1]
    errs = []
    for f in range(24):
        pr = predictions_at("batch-drag", a.t[f:f + 1], a.xyz[f:f + 1],
                            a.t[f:f + 1, :1] + 0.25, gravity=a.gravity[f])[0]
        errs.append(np.linalg.norm(pr.positions(last[f:f + 1])[0] - a.truth[f, m[f] - 1]))
    assert np.median(errs) <= 0.03 and np.percentile(errs, 90) <= 0.08


def test_fit_flight_capture_times_help_a_per_frame_filter():
    """fit_flight(capture=True): the kf fed recovered capture times errs less than on the
    raw receive stamps (1 ms delays at 200 Hz; 5 seeded drag-free flights)."""
    raw, cap = [], []
    for seed in range(5):
        rng = np.random.default_rng(200 + seed)
        t, p, throw = _flight(rng, 0.0, jitter=1e-3)
        truth = throw.ball(np.array([0.7]))[0]
        for out, flag in ((raw, False), (cap, True)):
            pred = fit_flight(t, p, "kf", until=t[0] + 0.25, capture=flag)
            out.append(np.linalg.norm(pred.positions(np.array([1.7e9 + 0.7]))[0] - truth))
    assert np.median(cap) < 0.7 * np.median(raw)


def _fine_positions(x, tau, steps=2000):
    """Positions ``(S, W, 3)`` at ``tau`` from the state ``x`` ``(S, 7)`` at tau = 0: plain
    RK4 of the dragged ball with ``steps`` steps to every sample (no sensitivities)."""
    p = np.repeat(x[:, None, :3], tau.shape[1], axis=1)
    v = np.repeat(x[:, None, 3:6], tau.shape[1], axis=1)
    k = np.exp(x[:, 6])[:, None]
    h = np.nan_to_num(tau) / steps
    for _ in range(steps):
        p, v = rk4_step(p, v, h, k)
    return p


def test_residuals_match_a_fine_integration_with_their_jacobian():
    """The node + Hermite integration against fine RK4 to every sample, and its Jacobian
    against central differences of that integration; samples before and after tau = 0
    (the clock model can put a capture instant after the newest stamp) and holes."""
    rng = np.random.default_rng(3)
    s_n, w = 3, 90
    tau = -np.arange(w)[::-1] / 200.0 + rng.normal(0, 5e-4, (s_n, w))
    tau[:, -1] = 0.0
    tau[1, -4:] = [0.002, 0.005, 0.009, 0.0126]
    tau[0, :30] = np.nan
    tau[2, 40:45] = np.nan
    fin = np.isfinite(tau)
    x = np.zeros((s_n, 7))
    x[:, :3] = rng.normal(0, 1, (s_n, 3))
    x[:, 3:6] = [[0.5, -6.0, 3.0], [-1.0, -8.0, 4.0], [0.0, -4.0, 1.0]]
    x[:, 6] = np.log(KT * np.array([1.0, 2.0, 0.5]))
    pos, jac = BatchDragFit()._residuals(x, tau, fin)
    ref = _fine_positions(x, tau)
    np.testing.assert_allclose(np.where(fin[..., None], pos - ref, 0.0), 0.0, atol=1e-7)
    for col in range(3, 7):  # d p / d v0 (3 columns) and d p / d log k
        dx = np.zeros(7)
        dx[col] = 1e-4
        num = (_fine_positions(x + dx, tau, 400) - _fine_positions(x - dx, tau, 400)) / 2e-4
        np.testing.assert_allclose(np.where(fin[..., None], jac[..., col] - num, 0.0), 0.0,
                                   atol=1e-6)
    np.testing.assert_array_equal(jac[..., :3], np.broadcast_to(np.eye(3), jac[..., :3].shape))


def test_row_quantiles_equal_numpys():
    rng = np.random.default_rng(4)
    for _ in range(300):
        x = rng.normal(size=(4, int(rng.integers(1, 30)))) * 10.0 ** rng.uniform(-6, 3)
        x[rng.random(x.shape) < rng.uniform(0, 0.9)] = np.nan
        x[0, :] = np.nan  # an all-NaN row gives NaN
        for q in (0.1, 0.5, 0.75):
            with np.errstate(all="ignore"), pytest.warns(RuntimeWarning):
                ref = np.nanmedian(x, axis=1) if q == 0.5 else np.nanquantile(x, q, axis=1)
            np.testing.assert_array_equal(nan_quantile_rows(x, q), ref)
