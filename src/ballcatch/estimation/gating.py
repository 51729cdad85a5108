"""Outlier gating: a Mahalanobis (chi-square) test of each new measurement.

A measurement ``p`` at ``t`` is compared with the current prediction before it
is used: innovation e = p - p_pred(t), innovation covariance S = (prediction
covariance at t) + R (measurement noise). The squared Mahalanobis distance
d² = eᵀ S⁻¹ e is chi-square with 3 degrees of freedom for a good sample when R
is known; when R is estimated from residuals with nu degrees of freedom, d²/3
follows Fisher's F(3, nu) instead, whose quantile is much larger for small nu
(the gate is then wide while the noise level is uncertain). A sample whose d²
exceeds the ``probability`` quantile is *gated out*: not used, counted in
``n_gated``. Good samples are lost at the rate 1 - probability (0.01 % by default:
the 0.9999 quantile, about 4.6 sd for 3 degrees of freedom; 0.999 until 2026-12-18 cut
the samples a drag-free model drifts from on a dragged ball, docs/real_flights.md).

The gate cannot judge the samples that build the first fit (before a
prediction exists): an outlier among them corrupts the start — and so does the
release phase of a real throw (the first ~50 ms still carry the hand's push).
Such a start predicts the free flight badly *and* with a tiny noise estimate,
so every later sample fails the gate and, without a remedy, the filter is
locked out for the rest of the flight. The remedy (:class:`RestartOnStreak`,
on every gated estimator): after ``restart_after`` (default 6) *consecutive*
gated samples of a trial, that trial forgets all its samples and restarts from
those last rejected ones — a streak that long is not a run of outliers (a
single outlier among good samples is gated and forgotten) but a sign that the
model, not the samples, is wrong. A restart cannot lock out in turn: it
re-estimates the noise from the new start samples, and a further streak
restarts again. ``restart_after=None`` disables it (the old behaviour).

* The recursive estimators (:mod:`~ballcatch.estimation.rls`,
  :mod:`~ballcatch.estimation.kalman`, :mod:`~ballcatch.estimation.drag`) take
  ``gate=`` and gate with their own innovation covariance.
* :class:`Gated` wraps *any* :class:`~ballcatch.estimation.base.Estimator`
  (e.g. :class:`~ballcatch.estimation.least_squares.LeastSquares`), using its
  ``Prediction.cov`` and a measurement variance that is given (``sigma``) or
  estimated from the residuals of a free ballistic fit of the accepted samples.
"""

from __future__ import annotations

import numpy as np
from scipy import stats  # type: ignore[import-untyped]

from ballcatch.estimation.base import Estimator, Prediction
from ballcatch.estimation.initial_fit import PowerSums
from ballcatch.throws.projectile import G

#: Default gate probability: the share of good samples kept.
DEFAULT_GATE = 0.9999
#: Smallest measurement variance (m², = (0.1 mm)²) a gate assumes: noise-free data
#: would otherwise make d² a ratio of rounding errors.
VARIANCE_FLOOR = 1e-8
#: F quantiles are tabulated up to this many degrees of freedom; above, chi-square.
MAX_TABLE_DOF = 2000


#: Consecutive gated samples after which a gated estimator restarts from them, and how
#: much better they must fit each other than the filter (RestartOnStreak).
RESTART_AFTER = 6
CONSISTENT = 0.25


def restart_count(restart_after: int | None) -> int | None:
    """Validate a ``restart_after=`` option (None = never restart, else an integer >= 2)."""
    if restart_after is None:
        return None
    if isinstance(restart_after, bool) or not isinstance(restart_after, (int, np.integer)) \
            or restart_after < 2:
        raise ValueError(f"restart_after must be None or an integer >= 2, got {restart_after!r}")
    return int(restart_after)


class RestartOnStreak:
    """Mixin: restart a trial from its last ``k`` gated samples when they came in a row.

    The estimator provides ``forget(mask)`` (drop every sample of those
    trials), ``update`` and ``g``; it calls :meth:`_init_streak` in ``reset``
    and :meth:`_streak_step` at the end of ``update`` with the samples it
    gated, the ones it used and the innovation distance ``err`` (m). When a
    trial has ``k`` gated samples in a row, they restart it only if they agree
    with each other much better than with the filter — the RMS residual of
    their own g-known ballistic fit below ``CONSISTENT`` x the median
    innovation distance — which a model break (release phase, a wrong start)
    passes and a run of scattered outliers does not (those stay gated, and the
    streak slides on). The restart replays the samples through ``update``
    (other trials get t = NaN there: not advanced, not counted).
    """

    def _init_streak(self, n: int, k: int | None) -> None:
        self._streak_k = k
        self._replaying = False
        m = k or 1
        self._streak_n = np.zeros(n, dtype=np.int64)
        self._streak_t = np.zeros((n, m))
        self._streak_p = np.zeros((n, m, 3))
        self._streak_e = np.zeros((n, m))

    def _start_phase(self, use: np.ndarray, gated: np.ndarray, t: np.ndarray, p: np.ndarray,
                     e: np.ndarray) -> None:
        """After a filter's update step: feed the not-yet-started trials' samples to the
        start fit (``self._sums``; ``self._start(ready, t)`` once ``min_samples`` are in),
        count the used samples, and track the gate's rejection streaks (innovations ``e``
        ``(N, 3)`` m)."""
        start = use & ~self._init
        self._sums.add(start, t, p)
        ready = start & (self._sums.count >= self.min_samples)
        if ready.any():
            self._start(ready, t)
        self._n += use
        self._streak_step(gated, use, t, p, np.linalg.norm(e, axis=1))

    def _streak_step(self, gated: np.ndarray, used: np.ndarray, t: np.ndarray,
                     p: np.ndarray, err: np.ndarray) -> None:
        k = self._streak_k
        if k is None or self._replaying:
            return
        rows = np.nonzero(gated)[0]
        slot = self._streak_n[rows] % k
        self._streak_t[rows, slot] = t[rows]
        self._streak_p[rows, slot] = p[rows]
        self._streak_e[rows, slot] = err[rows]
        self._streak_n = np.where(gated, self._streak_n + 1, np.where(used, 0, self._streak_n))
        full = gated & (self._streak_n >= k)
        if full.any():
            order = np.argsort(self._streak_t, axis=1)  # the ring in time order
            tb = np.take_along_axis(self._streak_t, order, axis=1)
            pb = np.take_along_axis(self._streak_p, order[..., None], axis=1)
            full &= self._consistent(tb, pb, np.median(self._streak_e, axis=1), full)
            if full.any():
                self._restart(full, tb, pb)

    def _consistent(self, tb: np.ndarray, pb: np.ndarray, e_med: np.ndarray,
                    rows: np.ndarray) -> np.ndarray:
        sums = PowerSums(rows.size)
        for j in range(tb.shape[1]):
            sums.add(rows, tb[:, j], pb[:, j])
        fit = sums.fit(g_known=True, g=self.g)
        rms = np.sqrt(fit.rss.sum(axis=1) / tb.shape[1])
        return fit.ok & (rms < CONSISTENT * e_med)

    def _restart(self, mask: np.ndarray, tb: np.ndarray, pb: np.ndarray) -> None:
        self._streak_n[mask] = 0
        self.forget(mask)
        self._restarts += mask
        self._replaying = True
        try:
            for j in range(tb.shape[1]):
                self.update(np.where(mask, tb[:, j], np.nan), pb[:, j], mask)
        finally:
            self._replaying = False


def gate_probability(gate: float | bool | None) -> float | None:
    """Normalise a ``gate=`` option: None/False -> off, True -> 0.9999, p in (0, 1) -> p."""
    if gate is None or gate is False:
        return None
    if gate is True:
        return DEFAULT_GATE
    try:
        p = float(gate)
    except (TypeError, ValueError):
        raise ValueError(
            f"gate must be None, True or a probability in (0, 1), got {gate!r}") from None
    if not 0.0 < p < 1.0:
        raise ValueError(f"gate probability must be in (0, 1), got {gate!r}")
    return p


class GateThreshold:
    """Thresholds on d² of a ``dim``-D innovation at ``probability``.

    ``threshold()`` -> the chi-square quantile (known noise); ``threshold(dof)``
    with ``dof`` ``(N,)`` degrees of freedom of an estimated noise variance ->
    ``dim`` times the F(dim, dof) quantile per trial (+inf where dof < 1).
    """

    def __init__(self, probability: float, dim: int = 3):
        self.probability = probability
        self.dim = dim
        self.chi2 = float(stats.chi2.ppf(probability, dim))
        nu = np.arange(1, MAX_TABLE_DOF + 1)
        self._table = np.concatenate(([np.inf], dim * stats.f.ppf(probability, dim, nu)))

    def __call__(self, dof: np.ndarray | None = None) -> np.ndarray | float:
        if dof is None:
            return self.chi2
        dof = np.asarray(dof, dtype=float)
        idx = np.clip(np.floor(dof), 0, MAX_TABLE_DOF).astype(np.int64)
        return np.where(dof > MAX_TABLE_DOF, self.chi2, self._table[idx])


def mahalanobis2_diag(e: np.ndarray, var: np.ndarray) -> np.ndarray:
    """``(N,)`` squared Mahalanobis distance of ``e`` ``(N, 3)`` m; ``var`` ``(N, 3)`` m²."""
    return np.sum(e * e / var, axis=-1)


class Gated(RestartOnStreak):
    """Any estimator behind a chi-square gate.

    ``inner``: the estimator. ``gate``: gate probability (True = 0.9999).
    The wrapper keeps its own free ballistic least-squares fit (degree 1, 1, 2)
    of the accepted samples. Its residuals give the measurement variance r
    (pooled over the axes, with the F threshold) unless ``sigma`` (m) is given
    (chi-square threshold); its predictive variance r hᵀ(AᵀA)⁻¹h bounds the
    prediction variance from below, because an estimator's own covariance can
    be unreliable on few samples (least squares reports zero on 3). Per axis:

        S = max(inner prediction variance at t, r hᵀ(AᵀA)⁻¹h) + r

    The gate is armed once the inner prediction exists and the fit has at
    least ``min_samples`` samples (3: the F quantile is then wide).
    ``restart_after``: see :class:`RestartOnStreak` (needs ``inner.forget``).
    """

    def __init__(self, inner: Estimator, gate: float | bool = True, *, sigma: float | None = None,
                 min_samples: int = 3, restart_after: int | None = RESTART_AFTER):
        p = gate_probability(gate)
        if p is None:
            raise ValueError("Gated needs a gate probability (got None/False)")
        if sigma is not None and not (np.isfinite(sigma) and sigma > 0):
            raise ValueError(f"sigma must be a positive number of metres, got {sigma!r}")
        if min_samples < 3:
            raise ValueError(f"min_samples must be >= 3 (the free fit), got {min_samples!r}")
        self.restart_after = restart_count(restart_after)
        if self.restart_after is not None and not hasattr(inner, "forget"):
            raise ValueError(f"{inner.name} cannot forget a trial: use restart_after=None")
        self.inner = inner
        self.sigma = sigma
        self.min_samples = min_samples
        self.threshold = GateThreshold(p)
        self.name = f"{inner.name}+gate"
        self.g = getattr(inner, "g", G)
        self.reset(1)

    def reset(self, n: int) -> None:
        self.inner.reset(n)
        self._sums = PowerSums(n)
        self._gated = np.zeros(n, dtype=np.int64)
        self._restarts = np.zeros(n, dtype=np.int64)
        self._init_streak(n, self.restart_after)

    def forget(self, mask: np.ndarray) -> None:
        """Drop every sample of the trials where ``mask`` ``(N,)``."""
        self._sums.forget(mask)
        self.inner.forget(mask)

    @property
    def n_restarts(self) -> np.ndarray:
        """``(N,)`` restarts after a streak of gated samples."""
        return self._restarts

    @property
    def n_samples(self) -> np.ndarray:
        return self.inner.n_samples

    @property
    def n_rejected(self) -> np.ndarray:
        return self.inner.n_rejected

    @property
    def n_gated(self) -> np.ndarray:
        """``(N,)`` samples refused by the gate so far."""
        return self._gated

    def _fit_noise(self, fit) -> tuple[np.ndarray, np.ndarray | None]:
        if self.sigma is not None:
            return np.full(self._gated.size, max(self.sigma**2, VARIANCE_FLOOR)), None
        dof = np.maximum(fit.dof.sum(axis=1), 0.0)
        var = fit.rss.sum(axis=1) / np.maximum(dof, 1.0)
        return np.maximum(var, VARIANCE_FLOOR), dof

    def noise_variance(self) -> tuple[np.ndarray, np.ndarray | None]:
        """(variance ``(N,)`` m², degrees of freedom ``(N,)`` or None when ``sigma`` is given)."""
        return self._fit_noise(self._sums.fit(g_known=False))

    def update(self, t: np.ndarray, p: np.ndarray, valid: np.ndarray) -> None:
        t = np.asarray(t, dtype=float)
        p = np.asarray(p, dtype=float)
        valid = np.asarray(valid, dtype=bool)
        finite = np.isfinite(t) & np.all(np.isfinite(p), axis=1)
        use = valid & finite
        pred = self.inner.prediction()
        fit = self._sums.fit(g_known=False)
        var, dof = self._fit_noise(fit)
        at = np.where(use, t, pred.t_ref)
        e = np.where(use[:, None], p - pred.positions(at), 0.0)
        tau = np.where(use, t - fit.t0, 0.0)
        basis = np.stack((np.ones_like(tau), tau, tau * tau), axis=-1)
        own = var[:, None] * np.einsum("nk,nakl,nl->na", basis, fit.inv, basis)
        s = np.maximum(pred.position_std(at) ** 2, own) + var[:, None]
        armed = use & pred.ok & fit.ok & (self._sums.count >= self.min_samples)
        gated = armed & (mahalanobis2_diag(e, s) > self.threshold(dof))
        self._gated += gated
        self._sums.add(use & ~gated, t, p)
        self.inner.update(t, p, valid & ~gated)
        self._streak_step(gated, use & ~gated, t, p, np.linalg.norm(e, axis=1))

    def prediction(self) -> Prediction:
        return self.inner.prediction()
