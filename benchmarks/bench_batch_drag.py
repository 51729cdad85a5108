"""``batch-drag``'s window integration: nodes + Hermite against one RK4 run per sample.

    python3 benchmarks/bench_batch_drag.py [--rate 200] [--duration 0.6] [--batch 100]

The batch fit integrates its window (p, v and the sensitivities to v0 and k) from the
newest sample back to every sample, every Gauss–Newton step of every frame. Since
2026-12-18 it steps over equal intervals of at most ``max_step`` (now 1/30 s) and
interpolates the samples by cubic Hermite (``BatchDragFit._residuals``); before, it took one
RK4 step per sample interval, substeps of at most 1/60 s (``PerSample`` below, kept here as
the reference, with that step). Both run side by
side on the same measured stream (a tennis-ball throw, 1.5 mm noise, stamps jittered by
0.4 ms), for one trial and for a batch: median time of ``update`` + ``prediction`` per
frame, the ratio, and the largest difference of the predicted positions (m). Not a test.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from ballcatch.estimation.batch_drag import BatchDragFit
from ballcatch.estimation.drag_dynamics import rk4_sensitivity_step
from ballcatch.throws.drag import drag_trajectory


class PerSample(BatchDragFit):
    """The fit with the previous integration: one RK4 step (with substeps of at most
    ``max_step``, then 1/60 s) per sample interval, newest sample first."""

    def __init__(self, **params):
        super().__init__(**{"max_step": 1.0 / 60.0, **params})

    def _residuals(self, x, tau, fin):
        s_n, w_len = tau.shape
        p, v, k = x[:, :3].copy(), x[:, 3:6].copy(), np.exp(x[:, 6])
        sp, sv = np.zeros((s_n, 3, 4)), np.zeros((s_n, 3, 4))
        sv[:, :, :3] = np.eye(3)
        now = np.zeros(s_n)
        pos, jac = np.zeros((s_n, w_len, 3)), np.zeros((s_n, w_len, 3, 7))
        jac[:, :, :, :3] = np.eye(3)
        for j in range(w_len - 1, -1, -1):
            target = np.where(fin[:, j], tau[:, j], now)
            n_sub = np.ceil(np.abs(target - now) / self.max_step - 1e-9).astype(np.int64)
            h = (target - now) / np.maximum(n_sub, 1)
            for i in range(int(n_sub.max()) if n_sub.size else 0):
                p, v, sp, sv = rk4_sensitivity_step(p, v, sp, sv, np.where(i < n_sub, h, 0.0),
                                                    k, self.g, True)
            now = target
            pos[:, j], jac[:, j, :, 3:6] = p, sp[:, :, :3]
            jac[:, j, :, 6] = sp[:, :, 3] * k[:, None]
        return pos, jac


def stream(rate: float, duration: float, n: int, seed: int = 0):
    """Stamps ``(F, N)`` s and measured positions ``(F, N, 3)`` m of ``n`` tennis throws."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration, 1.0 / rate)
    p0 = np.array([0.0, 4.0, 1.0]) + rng.normal(0, 0.1, (n, 3))
    v0 = np.array([0.0, -7.0, 3.0]) + rng.normal(0, 0.3, (n, 3))
    pos, _ = drag_trajectory(p0, v0, t, "tennis")  # (F, N, 3)
    stamps = t[:, None] + np.abs(rng.normal(0, 4e-4, (t.size, n)))
    stamps = np.maximum.accumulate(stamps, axis=0)
    return stamps, pos + rng.normal(0, 0.0015, pos.shape)


def run(est, stamps, meas):
    """Per-frame seconds and the last frame's predicted positions 0.2 s ahead ``(N, 3)``."""
    n = stamps.shape[1]
    est.reset(n)
    valid = np.ones(n, dtype=bool)
    times = []
    for k in range(stamps.shape[0]):
        t0 = time.perf_counter()
        est.update(stamps[k], meas[k], valid)
        pred = est.prediction()
        times.append(time.perf_counter() - t0)
    tau = stamps[-1] + 0.2 - pred.t_ref
    c = pred.coef
    ahead = c[:, :, 0] + tau[:, None] * (c[:, :, 1] + tau[:, None] * c[:, :, 2])
    return times, np.where(pred.ok[:, None], ahead, np.nan)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rate", type=float, default=200.0, help="Hz")
    ap.add_argument("--duration", type=float, default=0.6, help="s of flight")
    ap.add_argument("--batch", type=int, default=100, help="trials in the batch run")
    a = ap.parse_args()
    if a.rate <= 0 or a.duration <= 0 or a.batch < 1:
        ap.error("--rate and --duration must be > 0 and --batch >= 1")
    print(f"batch-drag, {a.rate:g} Hz, {a.duration:g} s, window 96 samples; median per frame")
    for n in (1, a.batch):
        stamps, meas = stream(a.rate, a.duration, n)
        t_old, p_old = run(PerSample(), stamps, meas)
        t_new, p_new = run(BatchDragFit(), stamps, meas)
        m_old, m_new = statistics.median(t_old), statistics.median(t_new)
        diff = float(np.nanmax(np.abs(p_new - p_old)))
        print(f"N = {n:4d}: per sample {1e3 * m_old:8.2f} ms, nodes {1e3 * m_new:8.2f} ms "
              f"(x{m_old / m_new:.1f}); per trial {1e6 * m_old / n:.0f} / {1e6 * m_new / n:.0f} µs;"
              f" predictions 0.2 s ahead differ by <= {diff:.1e} m")


if __name__ == "__main__":
    main()
