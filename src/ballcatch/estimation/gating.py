"""Outlier gating: a Mahalanobis (chi-square) test of each new measurement.

A measurement ``p`` at ``t`` is compared with the current prediction before it
is used: innovation e = p - p_pred(t), innovation covariance S = (prediction
covariance at t) + R (measurement noise). The squared Mahalanobis distance
d² = eᵀ S⁻¹ e is chi-square with 3 degrees of freedom for a good sample when R
is known; when R is estimated from residuals with nu degrees of freedom, d²/3
follows Fisher's F(3, nu) instead, whose quantile is much larger for small nu
(the gate is then wide while the noise level is uncertain). A sample whose d²
exceeds the ``probability`` quantile is *gated out*: not used, counted in
``n_gated``. Good samples are lost at the rate 1 - probability (0.1 % by default).

The gate cannot judge the samples that build the first fit (before a
prediction exists): an outlier among them corrupts the start.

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

#: Default gate probability: the share of good samples kept.
DEFAULT_GATE = 0.999
#: Smallest measurement variance (m², = (0.1 mm)²) a gate assumes: noise-free data
#: would otherwise make d² a ratio of rounding errors.
VARIANCE_FLOOR = 1e-8
#: F quantiles are tabulated up to this many degrees of freedom; above, chi-square.
MAX_TABLE_DOF = 2000


def gate_probability(gate: float | bool | None) -> float | None:
    """Normalise a ``gate=`` option: None/False -> off, True -> 0.999, p in (0, 1) -> p."""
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


class Gated:
    """Any estimator behind a chi-square gate.

    ``inner``: the estimator. ``gate``: gate probability (True = 0.999).
    The wrapper keeps its own free ballistic least-squares fit (degree 1, 1, 2)
    of the accepted samples. Its residuals give the measurement variance r
    (pooled over the axes, with the F threshold) unless ``sigma`` (m) is given
    (chi-square threshold); its predictive variance r hᵀ(AᵀA)⁻¹h bounds the
    prediction variance from below, because an estimator's own covariance can
    be unreliable on few samples (least squares reports zero on 3). Per axis:

        S = max(inner prediction variance at t, r hᵀ(AᵀA)⁻¹h) + r

    The gate is armed once the inner prediction exists and the fit has at
    least ``min_samples`` samples (3: the F quantile is then wide).
    """

    def __init__(self, inner: Estimator, gate: float | bool = True, *, sigma: float | None = None,
                 min_samples: int = 3):
        p = gate_probability(gate)
        if p is None:
            raise ValueError("Gated needs a gate probability (got None/False)")
        if sigma is not None and not (np.isfinite(sigma) and sigma > 0):
            raise ValueError(f"sigma must be a positive number of metres, got {sigma!r}")
        if min_samples < 3:
            raise ValueError(f"min_samples must be >= 3 (the free fit), got {min_samples!r}")
        self.inner = inner
        self.sigma = sigma
        self.min_samples = min_samples
        self.threshold = GateThreshold(p)
        self.name = f"{inner.name}+gate"
        self.reset(1)

    def reset(self, n: int) -> None:
        self.inner.reset(n)
        self._sums = PowerSums(n)
        self._gated = np.zeros(n, dtype=np.int64)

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

    def prediction(self) -> Prediction:
        return self.inner.prediction()
