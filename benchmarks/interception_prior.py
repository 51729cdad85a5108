"""What knowing the throw set is worth: a filter whose prior is the grid (docs/interception.md).

The information bound (``study/information.py``) bounds strategies whose aim moves with
the data alone — a flat prior over throws. Issue 15's acceptance asks, where a target is
not met, for a proof that *no* strategy can meet it. A strategy that knows the throw set
is a strategy too, so any bound valid for every strategy is at least what such a one
catches. This script measures that: ``uncertain`` (at-once) fed by ``kf-q0-grid``, the
drag-free g-known Kalman filter with the measurement sigma given, whose prediction is
replaced by the moments of the posterior over the 315 throws of the centred grid (uniform
prior on the grid, the exact Gaussian likelihood of the filter's line coefficients). It
prints caught / delay-feasible for it and for the default ``kf-q0`` on the same draws
(common random numbers), with the paired difference::

    PYTHONPATH=src python3 benchmarks/interception_prior.py --rates 30,120 \\
        --noise 0.01,0.025 --seeds 0,1,2,3

``kf-q0-grid`` is registered only inside this script: it knows the answer set and is a
reference, never an estimator to use. Not a test: it prints, it asserts nothing.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from functools import partial

import numpy as np
from interception_crn import caught, condition_parser, count_line, interval, parse_conditions

from ballcatch.estimation.base import Prediction
from ballcatch.estimation.kalman import KalmanFilter
from ballcatch.estimation.registry import ESTIMATORS
from ballcatch.study.conditions import grid_throws
from ballcatch.throws.projectile import G


class GridPosterior(KalmanFilter):
    """kf-q0 whose prediction is the posterior mean and covariance of the line coefficients
    over a finite throw set (release points ``p0`` ``(K, 3)`` m at t = 0, velocities ``v``
    ``(K, 3)`` m/s), each throw equally likely a priori."""

    def __init__(self, p0: np.ndarray, v: np.ndarray, **params):
        super().__init__(process_noise=0.0, **params)
        self.p0, self.v = np.asarray(p0, float), np.asarray(v, float)
        self.name = "kf-q0-grid"

    def prediction(self) -> Prediction:
        p = super().prediction()
        if not p.ok.any():
            return p
        t = p.t_ref[:, None, None]
        gz = np.array([0.0, 0.0, self.g])
        pos = self.p0[None] + self.v[None] * t - 0.5 * gz * t * t  # (N, K, 3) at t_ref
        vel = self.v[None] - gz * t
        e0, e1 = pos - p.coef[:, None, :, 0], vel - p.coef[:, None, :, 1]
        a, b, d = (p.cov[:, None, :, i, j] for i, j in ((0, 0), (0, 1), (1, 1)))
        det = np.where(p.ok[:, None, None], a * d - b * b, 1.0)
        log_w = -0.5 * np.sum((d * e0 * e0 - 2 * b * e0 * e1 + a * e1 * e1) / det, axis=-1)
        w = np.exp(log_w - log_w.max(axis=1, keepdims=True))
        w /= w.sum(axis=1, keepdims=True)  # (N, K)
        m0, m1 = np.einsum("nk,nka->na", w, pos), np.einsum("nk,nka->na", w, vel)
        d0, d1 = pos - m0[:, None], vel - m1[:, None]
        coef, cov = p.coef.copy(), np.zeros_like(p.cov)
        coef[:, :, 0], coef[:, :, 1] = m0, m1
        cov[:, :, 0, 0] = np.einsum("nk,nka->na", w, d0 * d0)
        cov[:, :, 0, 1] = cov[:, :, 1, 0] = np.einsum("nk,nka->na", w, d0 * d1)
        cov[:, :, 1, 1] = np.einsum("nk,nka->na", w, d1 * d1)
        ok = p.ok[:, None, None]
        return Prediction(coef=np.where(ok, coef, p.coef), t_ref=p.t_ref, ok=p.ok,
                          cov=np.where(ok[..., None], cov, p.cov))


def grid_filter(*, gravity=None, sigma: float | None = None, **params) -> GridPosterior:
    """The registry factory: the centred grid as the prior (drag-free, gravity along -z;
    ``sigma`` m as :class:`KalmanFilter`'s, None = estimated)."""
    if gravity is not None and not np.allclose(gravity, (0.0, 0.0, -G)):
        raise ValueError("kf-q0-grid assumes gravity along -z")
    th = grid_throws("centred")
    return GridPosterior(th.p0, th.v, sigma=sigma, g=G, **params)


ESTIMATORS["kf-q0-grid"] = grid_filter


def counts(estimator: str, rate: float, noise: float, seed: int) -> tuple[int, int]:
    if estimator == "kf-q0-grid":  # the filter is told sigma (a prior on the throw set only)
        ESTIMATORS["kf-q0-grid"] = partial(grid_filter, sigma=noise)
    return caught("uncertain", estimator, rate, noise, "none", seed)


def main() -> None:
    ap = condition_parser(__doc__.splitlines()[0])
    a = parse_conditions(ap)
    seeds = [int(s) for s in a.seeds.split(",")]
    levels = [float(n) for n in a.noise.split(",")]
    if min(levels) <= 0:  # checked before any run, not after the first conditions
        ap.error("--noise levels must be > 0 (the grid filter is told sigma)")
    with ProcessPoolExecutor(max_workers=a.jobs) as pool:
        for rate in (float(r) for r in a.rates.split(",")):
            for noise in levels:
                row = {}
                for est in ("kf-q0", "kf-q0-grid"):
                    res = list(pool.map(partial(counts, est, rate, noise), seeds))
                    row[est] = np.array([c for c, _ in res])
                    print(count_line(f"{rate:g} Hz sigma={noise:g} uncertain/{est}", row[est],
                                     res[0][1]), flush=True)
                print(f"  paired difference (grid - flat prior) "
                      f"{interval(row['kf-q0-grid'] - row['kf-q0'])}", flush=True)


if __name__ == "__main__":
    main()
