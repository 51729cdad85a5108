"""Recursive least squares of the ballistic polynomial, with optional forgetting (SPEC §6).

Same model as :class:`~ballcatch.estimation.least_squares.LeastSquares`: per
axis theta·h(tau), h = (1, tau) for x and y and (1, tau, tau²) for z (or a line
through z + g tau²/2 with ``g_known``), tau = t - t_first. The first
``min_samples`` samples are solved as a batch (exponentially weighted when
lambda < 1); every later sample updates theta and P = (Aᵀ W A)⁻¹ recursively:

    s = lambda + hᵀ P h              (innovation scale)
    K = P h / s                      (gain)
    e = y - hᵀ theta                 (a-priori residual)
    theta <- theta + K e
    P <- (P - K hᵀ P) / lambda
    J <- lambda J + lambda e² / s    (weighted residual sum of squares)

With lambda = 1 this is exactly the batch least-squares solution (to
rounding), and the covariance reported is the same ``J / (n - parameters) · P``.
With lambda < 1 old samples weigh lambda**age: the fit follows a path that is
not a parabola (drag) at the price of more noise; memory ≈ 1 / (1 - lambda)
samples.
"""

from __future__ import annotations

import numpy as np

from ballcatch.estimation.base import Prediction, SampleCounters
from ballcatch.estimation.gating import (
    RESTART_AFTER,
    VARIANCE_FLOOR,
    GateThreshold,
    RestartOnStreak,
    gate_probability,
    mahalanobis2_diag,
    restart_count,
)
from ballcatch.estimation.initial_fit import PowerSums, axis_degrees
from ballcatch.throws.projectile import G


class RecursiveLeastSquares(SampleCounters, RestartOnStreak):
    """Batched recursive least squares.

    ``forgetting``: lambda in (0, 1] per sample. ``g_known``: fix the z
    curvature at -g/2. ``min_samples``: batch-fitted samples before the
    recursion (>= the parameter count: 3, or 2 with ``g_known``). ``gate``:
    chi-square gate probability (True = 0.9999; None = off), see
    :mod:`~ballcatch.estimation.gating`; the noise variance is J / dof.
    ``restart_after``: with a gate, restart after that many consecutive gated
    samples (gating.RestartOnStreak; None = never).
    """

    def __init__(self, *, forgetting: float = 1.0, g_known: bool = False, g: float = G,
                 min_samples: int | None = None, gate: float | bool | None = None,
                 restart_after: int | None = RESTART_AFTER):
        if not (np.isfinite(forgetting) and 0.0 < forgetting <= 1.0):
            raise ValueError(f"forgetting factor must be in (0, 1], got {forgetting!r}")
        n_par = 2 if g_known else 3
        self.min_samples = n_par if min_samples is None else int(min_samples)
        if self.min_samples < n_par:
            raise ValueError(f"min_samples must be >= {n_par} for this fit, got {min_samples!r}")
        self.forgetting = float(forgetting)
        self.g_known = g_known
        self.g = g
        self.degrees = axis_degrees(g_known)
        p = gate_probability(gate)
        self.gate = None if p is None else GateThreshold(p)
        self.restart_after = restart_count(restart_after)
        base = "rls-g" if g_known else "rls"
        self.name = base if forgetting == 1.0 else f"{base}-f{forgetting:g}"
        if self.gate is not None:
            self.name += "+gate"
        self.reset(1)

    def reset(self, n: int) -> None:
        self._sums = PowerSums(n, self.forgetting)
        self._init = np.zeros(n, dtype=bool)
        self._theta = np.zeros((n, 3, 3))
        self._P = np.zeros((n, 3, 3, 3))
        self._J = np.zeros((n, 3))
        self._weight = np.zeros(n)
        self._t0 = np.zeros(n)
        self._reset_counters(n)
        self._mask = np.array([[1.0, 1.0, float(d >= 2)] for d in self.degrees])  # (3 axes, 3)
        self._init_streak(n, self.restart_after if self.gate is not None else None)

    def forget(self, mask: np.ndarray) -> None:
        """Drop every sample of the trials where ``mask`` ``(N,)`` (they start afresh)."""
        self._sums.forget(mask)
        self._init[mask] = False
        self._n[mask] = 0

    def noise_variance(self) -> tuple[np.ndarray, np.ndarray]:
        """Per-axis residual variance ``(N, 3)`` m² and its degrees of freedom ``(N, 3)``."""
        dof = self._weight[:, None] - self._mask.sum(axis=1)
        return self._J / np.maximum(dof, 1.0), dof

    def _regressors(self, tau: np.ndarray) -> np.ndarray:
        return np.stack((np.ones_like(tau), tau, tau * tau), axis=-1)[:, None, :] * self._mask

    def update(self, t: np.ndarray, p: np.ndarray, valid: np.ndarray) -> None:
        t = np.asarray(t, dtype=float)
        p = np.asarray(p, dtype=float)
        valid = np.asarray(valid, dtype=bool)
        finite = np.isfinite(t) & np.all(np.isfinite(p), axis=1)
        self._rejected += valid & ~finite
        use = valid & finite
        lam = self.forgetting
        # Recursive step where already initialised.
        rec = use & self._init
        tau = np.where(rec, t - self._t0, 0.0)
        h = self._regressors(tau)  # (N, 3, 3)
        y = np.where(rec[:, None], p, 0.0)
        if self.g_known:
            y[:, 2] += 0.5 * self.g * tau * tau
        Ph = np.sum(self._P * h[:, :, None, :], axis=-1)  # (N, 3, 3)
        s = lam + np.sum(h * Ph, axis=-1)  # (N, 3)
        e = y - np.sum(h * self._theta, axis=-1)
        gated = np.zeros_like(use)
        if self.gate is not None:
            # Noise variance pooled over the axes (isotropic noise): more dof early on.
            dof = np.maximum(self._weight[:, None] - self._mask.sum(axis=1), 0.0).sum(axis=1)
            var = np.maximum(self._J.sum(axis=1) / np.maximum(dof, 1.0), VARIANCE_FLOOR)
            d2 = mahalanobis2_diag(e, var[:, None] * s / lam)
            gated = rec & (d2 > self.gate(dof))
            self._gated += gated
            rec &= ~gated
            use &= ~gated
        K = Ph / s[..., None]
        upd = rec[:, None, None]
        self._theta = np.where(upd, self._theta + K * e[..., None], self._theta)
        P = (self._P - K[..., :, None] * Ph[..., None, :]) / lam
        P = 0.5 * (P + np.swapaxes(P, -1, -2))
        self._P = np.where(upd[..., None], P, self._P)
        self._J = np.where(rec[:, None], lam * self._J + lam * e * e / s, self._J)
        self._weight = np.where(rec, lam * self._weight + 1.0, self._weight)
        # Batch phase until min_samples, then initialise from the fit.
        start = use & ~self._init
        self._sums.add(start, t, p)
        ready = start & (self._sums.count >= self.min_samples)
        if ready.any():
            fit = self._sums.fit(self.g_known, self.g)
            ready &= fit.ok
            self._theta = np.where(ready[:, None, None], fit.theta, self._theta)
            self._P = np.where(ready[:, None, None, None], fit.inv, self._P)
            self._J = np.where(ready[:, None], fit.rss, self._J)
            self._weight = np.where(ready, self._sums.weight, self._weight)
            self._t0 = np.where(ready, fit.t0, self._t0)
            self._init |= ready
        self._n += use
        self._streak_step(gated, use, t, p, np.linalg.norm(e, axis=1))

    def prediction(self) -> Prediction:
        ok = self._init
        coef = self._theta.copy()
        if self.g_known:
            coef[:, 2, 2] = -0.5 * self.g
        var, _ = self.noise_variance()
        cov = var[..., None, None] * self._P
        coef = np.where(ok[:, None, None], coef, 0.0)
        cov = np.where(ok[:, None, None, None], cov, 0.0)
        return Prediction(coef=coef, t_ref=np.where(ok, self._t0, 0.0), ok=ok, cov=cov)
