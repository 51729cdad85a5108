"""A linear Kalman filter on the ball state (p, v) under constant gravity (SPEC §6).

State per trial: position p (m) and velocity v (m/s), world frame; dynamics
p' = v, v' = -g e_z, plus white acceleration noise of spectral density ``q``
(m²/s³) on every axis. Measurements: p with noise R = r I. Because the
dynamics, the noise and the start covariance are all per axis, the filter is
three independent 2-state filters (position, velocity) per trial, written out
elementwise (no matrix routines: batch == loop bit for bit).

Start: after ``min_samples`` samples, the g-known least-squares fit of those
samples gives the state at the latest sample time (p = c0 + c1 tau - g tau²/2
for z) and its covariance r T (AᵀA)⁻¹ Tᵀ (T maps line coefficients to p, v at
tau): no hand-tuned start covariance. r = sigma² if ``sigma`` is given, else
the fit's residual variance pooled over the three axes (dof 3 (m - 2)),
floored at ``sigma_floor``². With q = 0 the filter *is* recursive least squares:
it reproduces the batch g-known fit of all samples so far.

Then per update at time t:

    time update (dt = t - t_state):  p <- p + v dt - g/2 dt² e_z,  v <- v - g dt e_z
        Ppp <- Ppp + 2 dt Ppv + dt² Pvv + q dt³/3
        Ppv <- Ppv + dt Pvv + q dt²/2,   Pvv <- Pvv + q dt
    measurement update (valid samples): e = m - p,  S = Ppp + r
        p <- p + Ppp/S e,   v <- v + Ppv/S e
        Ppp <- Ppp r/S,   Ppv <- Ppv r/S,   Pvv <- Pvv - Ppv²/S

The time update runs for every call (valid measurement or not), so the
prediction refers to the latest time seen: ``t_ref`` = t_state, coefficients
(p, v, -g/2 for z), covariance [[Ppp, Ppv, 0], [Ppv, Pvv, 0], [0, 0, 0]] per
axis. A measurement older than the state (out of order) is rejected.
"""

from __future__ import annotations

import numpy as np

from ballcatch.estimation.base import Prediction, SampleCounters
from ballcatch.estimation.gating import (
    RESTART_AFTER,
    GateThreshold,
    RestartOnStreak,
    gate_probability,
    mahalanobis2_diag,
    restart_count,
)
from ballcatch.estimation.initial_fit import PowerSums
from ballcatch.throws.projectile import G

#: Default white-acceleration process noise density (m²/s³): small, so that a
#: drag-free ball is tracked almost as tightly as by least squares.
PROCESS_NOISE = 1e-3
#: Default smallest measurement sigma (m) when it is estimated from residuals.
SIGMA_FLOOR = 1e-4


class KalmanFilter(SampleCounters, RestartOnStreak):
    """Batched constant-gravity Kalman filter on (p, v), started from a least-squares fit.

    ``sigma`` (m): per-axis measurement noise, or None to estimate it from the
    start fit's residuals. ``process_noise`` q (m²/s³). ``min_samples``: samples
    of the start fit (>= 2; >= 3 when sigma is estimated). ``gate``: chi-square
    gate probability (True = 0.9999, None = off; F(3, dof) quantile when sigma is
    estimated). ``restart_after``: with a gate, restart a trial from its last
    that many consecutive gated samples (gating.RestartOnStreak; None = never).
    """

    def __init__(self, *, sigma: float | None = None, process_noise: float = PROCESS_NOISE,
                 min_samples: int = 4, sigma_floor: float = SIGMA_FLOOR, g: float = G,
                 gate: float | bool | None = None, restart_after: int | None = RESTART_AFTER):
        if sigma is not None and not (np.isfinite(sigma) and sigma > 0):
            raise ValueError(f"sigma must be a positive number of metres or None, got {sigma!r}")
        if not (np.isfinite(process_noise) and process_noise >= 0):
            raise ValueError(f"process noise must be >= 0 m²/s³, got {process_noise!r}")
        if min_samples < (2 if sigma is not None else 3):
            raise ValueError(f"min_samples too small: {min_samples!r} (2 with sigma, else 3)")
        if not (np.isfinite(sigma_floor) and sigma_floor > 0):
            raise ValueError(f"sigma_floor must be > 0 m, got {sigma_floor!r}")
        self.sigma = sigma
        self.q = float(process_noise)
        self.min_samples = int(min_samples)
        self.sigma_floor = float(sigma_floor)
        self.g = g
        p = gate_probability(gate)
        self.gate = None if p is None else GateThreshold(p)
        self.restart_after = restart_count(restart_after)
        self.name = "kf" + ("+gate" if self.gate is not None else "")
        self.reset(1)

    def reset(self, n: int) -> None:
        self._sums = PowerSums(n)
        self._init = np.zeros(n, dtype=bool)
        self._t = np.zeros(n)
        self._p = np.zeros((n, 3))
        self._v = np.zeros((n, 3))
        self._ppp = np.zeros((n, 3))
        self._ppv = np.zeros((n, 3))
        self._pvv = np.zeros((n, 3))
        self._r = np.zeros(n)
        self._r_dof = np.zeros(n)
        self._reset_counters(n)
        self._gz = np.array([0.0, 0.0, self.g])
        self._init_streak(n, self.restart_after if self.gate is not None else None)

    def forget(self, mask: np.ndarray) -> None:
        """Drop every sample of the trials where ``mask`` ``(N,)`` (they start afresh)."""
        self._sums.forget(mask)
        self._init[mask] = False
        self._n[mask] = 0

    def noise_variance(self) -> tuple[np.ndarray, np.ndarray | None]:
        """Measurement variance r ``(N,)`` m² and its dof ``(N,)`` (None when sigma is given)."""
        return self._r, (None if self.sigma is not None else self._r_dof)

    def update(self, t: np.ndarray, p: np.ndarray, valid: np.ndarray) -> None:
        t, p, t_ok, use = self._accept(t, p, valid)
        # Time update of every started trial to t.
        adv = self._init & t_ok
        dt = np.where(adv, t - self._t, 0.0)[:, None]
        q = self.q
        self._p = self._p + dt * self._v - (0.5 * dt * dt) * self._gz
        self._v = self._v - dt * self._gz
        self._ppp = self._ppp + 2.0 * dt * self._ppv + dt * dt * self._pvv + (q / 3.0) * dt**3
        self._ppv = self._ppv + dt * self._pvv + (0.5 * q) * dt * dt
        self._pvv = self._pvv + q * dt
        self._t = np.where(adv, t, self._t)
        # Measurement update.
        rec = use & self._init
        r = self._r[:, None]
        e = np.where(rec[:, None], p - self._p, 0.0)
        S = self._ppp + r
        gated = np.zeros_like(use)
        if self.gate is not None:
            var, dof = self.noise_variance()
            gated = rec & (mahalanobis2_diag(e, np.where(rec[:, None], S, 1.0)) > self.gate(dof))
            self._gated += gated
            rec &= ~gated
            use &= ~gated
        m = rec[:, None]
        Sd = np.where(m, S, 1.0)
        kp, kv = self._ppp / Sd, self._ppv / Sd
        self._p = np.where(m, self._p + kp * e, self._p)
        self._v = np.where(m, self._v + kv * e, self._v)
        self._pvv = np.where(m, self._pvv - kv * self._ppv, self._pvv)
        self._ppp = np.where(m, self._ppp * r / Sd, self._ppp)
        self._ppv = np.where(m, self._ppv * r / Sd, self._ppv)
        # Start phase: least-squares fit of the first min_samples samples.
        self._start_phase(use, gated, t, p, e)

    def _start(self, ready: np.ndarray, t: np.ndarray) -> None:
        fit = self._sums.fit(g_known=True, g=self.g)
        ready &= fit.ok
        tau = (t - fit.t0)[:, None]
        c0, c1 = fit.theta[..., 0], fit.theta[..., 1]  # (N, 3): line coefficients
        i00, i01, i11 = fit.inv[..., 0, 0], fit.inv[..., 0, 1], fit.inv[..., 1, 1]
        if self.sigma is not None:
            r = np.full(t.shape, self.sigma**2)
            dof = np.zeros(t.shape)
        else:
            r = fit.pooled_variance(self.sigma_floor**2)
            dof = fit.dof.sum(axis=1)
        rr = r[:, None]
        m = ready[:, None]
        self._p = np.where(m, c0 + c1 * tau - (0.5 * tau * tau) * self._gz, self._p)
        self._v = np.where(m, c1 - tau * self._gz, self._v)
        self._ppp = np.where(m, rr * (i00 + 2.0 * tau * i01 + tau * tau * i11), self._ppp)
        self._ppv = np.where(m, rr * (i01 + tau * i11), self._ppv)
        self._pvv = np.where(m, rr * i11, self._pvv)
        self._r = np.where(ready, r, self._r)
        self._r_dof = np.where(ready, dof, self._r_dof)
        self._t = np.where(ready, t, self._t)
        self._init |= ready

    def prediction(self) -> Prediction:
        ok = self._init
        n = ok.size
        coef = np.zeros((n, 3, 3))
        coef[:, :, 0], coef[:, :, 1] = self._p, self._v
        coef[:, 2, 2] = -0.5 * self.g
        cov = np.zeros((n, 3, 3, 3))
        cov[:, :, 0, 0], cov[:, :, 1, 1] = self._ppp, self._pvv
        cov[:, :, 0, 1] = cov[:, :, 1, 0] = self._ppv
        coef = np.where(ok[:, None, None], coef, 0.0)
        cov = np.where(ok[:, None, None, None], cov, 0.0)
        return Prediction(coef=coef, t_ref=np.where(ok, self._t, 0.0), ok=ok, cov=cov)
