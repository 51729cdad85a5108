"""Several samples per trial and frame (sample slots): recordings whose stamps bunch.

A recorded flight is replayed on a fixed frame clock at its median rate; with jittered
stamps two samples sometimes fall within one frame. The frame then delivers both, in time
order, as slots ``(N, S, ...)``; an unused slot is invalid with a NaN stamp.
"""

from __future__ import annotations

import numpy as np
import pytest

from ballcatch.estimation import ESTIMATORS, make_estimator
from ballcatch.pipeline import FrameClock, PipelineConfig, initial, on_frame
from ballcatch.sim.recorded import RecordedTrial

G = np.array([0.0, 0.0, 9.81])
P0, V0 = np.array([0.1, 3.0, 1.0]), np.array([0.3, -4.5, 3.0])


def truth(t: np.ndarray) -> np.ndarray:
    t = np.asarray(t, float)[..., None]
    return P0 + V0 * t - 0.5 * G * t * t


@pytest.mark.parametrize("name", sorted(ESTIMATORS))
def test_an_invalid_slot_with_a_nan_stamp_changes_nothing(name):
    """Every registered estimator: an extra update (NaN stamp, NaN position, invalid)
    before each real one leaves predictions, times and counters bit for bit unchanged."""
    rng = np.random.default_rng(3)
    n, rate = 4, 60.0
    a, b = make_estimator(name), make_estimator(name)
    a.reset(n)
    b.reset(n)
    for k in range(30):
        t = np.full(n, k / rate) + rng.uniform(0, 2e-3, n)
        p = truth(t) + rng.normal(0, 0.005, (n, 3))
        valid = rng.random(n) > 0.1
        a.update(t, p, valid)
        b.update(np.full(n, np.nan), np.full((n, 3), np.nan), np.zeros(n, bool))
        b.update(t, p, valid)
        pa, pb = a.prediction(), b.prediction()
        assert np.array_equal(pa.ok, pb.ok)
        np.testing.assert_array_equal(pa.coef[pa.ok], pb.coef[pb.ok])
        np.testing.assert_array_equal(pa.t_ref[pa.ok], pb.t_ref[pb.ok])
    assert np.array_equal(a.n_rejected, b.n_rejected)
    assert np.array_equal(a.n_samples, b.n_samples)


@pytest.mark.parametrize("latency", [0.0, 0.03])
def test_slots_reach_the_estimator_as_if_fed_one_by_one(latency):
    """Two trials, frames at 30 Hz, samples at irregular times: trial 0 gets 2 samples in
    some frames, trial 1 one (its other slot unused). The chain's estimator must end where
    an estimator fed the same samples one at a time ends (batch == loop)."""
    rate = 30.0
    cfg = PipelineConfig(estimator="kf", strategy="time-aware",
                         clock=FrameClock(rate, latency=latency))
    n = 2
    q0 = np.zeros((n, 3))
    state = initial(cfg, n, q0)
    ref = [make_estimator("kf"), make_estimator("kf")]
    for e in ref:
        e.reset(1)
    rng = np.random.default_rng(5)
    fed = [[], []]
    for k in range(20):
        t = k / rate
        ts = np.array([[t - 0.02, t - 0.004], [np.nan, t - 0.001]])
        valid = np.array([[True, True], [False, True]])
        p = np.where(valid[..., None], truth(np.nan_to_num(ts)) + rng.normal(0, 0.003, (n, 2, 3)),
                     np.nan)
        state, _ = on_frame(state, t, p, valid, q0, t_measured=ts)
        for i in range(n):
            for j in range(2):
                if valid[i, j]:
                    fed[i].append((ts[i, j], p[i, j]))
    lag = cfg.clock.latency_frames
    for i in range(n):
        # the chain has passed on all but the last `lag` frames' samples
        per_frame = 2 if i == 0 else 1
        for t_s, p_s in fed[i][: len(fed[i]) - lag * per_frame]:
            ref[i].update(np.array([t_s]), p_s[None], np.array([True]))
    pred = state.estimator.prediction()
    for i in range(n):
        r = ref[i].prediction()
        assert pred.ok[i] and r.ok[0]
        np.testing.assert_allclose(pred.coef[i], r.coef[0], rtol=0, atol=1e-12)
        assert pred.t_ref[i] == r.t_ref[0]
    assert state.estimator.n_samples.tolist() == [40 - 2 * lag, 20 - lag]


def test_a_recorded_frame_delivers_every_bunched_sample_in_order():
    tau = np.array([0.0, 0.01, 0.012, 0.03, 0.031, 0.032, 0.05])
    samples = truth(tau)
    trial = RecordedTrial(p0=P0, v0=V0, ball=None, tau=tau, samples=samples, rate=50.0,
                          rms=0.0)
    hook = trial.measurements()
    got = []
    for k, t in enumerate(np.arange(4) / 50.0):
        p, valid, stamp = hook(k, float(t), None)
        got.append((np.shape(valid), np.asarray(stamp).ravel().tolist()))
        if np.ndim(valid) == 2:
            np.testing.assert_array_equal(p[0], samples[np.isin(tau, stamp[0])])
    assert got == [((1,), [0.0]), ((1, 2), [0.01, 0.012]), ((1, 3), [0.03, 0.031, 0.032]),
                   ((1,), [0.05])]
