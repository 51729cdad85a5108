"""When to move: the catch point's predicted error against what the arm can still correct.

The ``wait`` timing and the hybrid switch need a test that says "the prediction is good
enough to commit to". SPEC §6's test (:class:`~ballcatch.estimation.stability.StabilityTracker`,
``stability="spread"``) asks the catch point to stay within 2 cm over 0.2 s; under
measurement noise of 1 cm or more it is rarely met, so a waiting arm hardly moves. The
test here (``stability="covariance"``) reads the estimator's covariance instead:

    ready  <=>  k * s_perp(t_c) <= floor + v_ref * max(slack, 0)   for ``confirm`` frames,

with s_perp(t_c) (m) the root of the predicted position's variance perpendicular to the
predicted velocity at the catch instant t_c (:func:`perpendicular_variance`; the error
along the path only shifts *when* the ball passes, not *where*), k = 2 (two sigma),
``floor`` the error that needs no correction (default 2 cm, SPEC §6's threshold) and
``slack`` (s) the time the arm has to spare at the catch point (time-aware: its margin;
closest point: the time left after a straight move at v_ref): an error the arm can still
absorb by moving at v_ref later does not need to be resolved before it starts. Latched
once met. ``confirm`` consecutive frames guard against the first fits, whose residual
variance has almost no degrees of freedom (3 samples: the z fit has none).
"""

from __future__ import annotations

import numpy as np

from ballcatch.estimation.base import Prediction
from ballcatch.estimation.stability import STABLE_THRESHOLD, StabilityTracker, default_window

#: The stability tests a waiting strategy may use.
STABILITY_TESTS = ("spread", "covariance")
#: Sigmas of perpendicular error that must fit within the allowance.
CONFIDENCE_K = 2.0


def check_stability(name: str) -> str:
    if name not in STABILITY_TESTS:
        raise ValueError(f"unknown stability test {name!r}; valid: {', '.join(STABILITY_TESTS)}")
    return name


def axis_variance(cov: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Per-axis variance (m²) of the predicted position at ``tau`` (s since t_ref).

    ``cov`` ``(N, 3 axes, 3, 3)`` coefficient covariance; ``tau`` ``(N,)`` or ``(N, K)``.
    Returns ``(N, 3)`` or ``(N, K, 3)``.
    """
    tau = np.asarray(tau, dtype=float)
    c = cov if tau.ndim == 1 else cov[:, None]
    t1 = tau[..., None]
    t2 = t1 * t1
    var = (c[..., 0, 0] + 2 * c[..., 0, 1] * t1 + (2 * c[..., 0, 2] + c[..., 1, 1]) * t2
           + 2 * c[..., 1, 2] * t1 * t2 + c[..., 2, 2] * t2 * t2)
    return np.clip(var, 0.0, None)


def _along_split(coef: np.ndarray, cov: np.ndarray, tau: np.ndarray):
    """Per-axis variance ``(..., 3)`` m² at ``tau``, the predicted speed² ``(...)`` and the
    variance along the predicted velocity ``(...)`` m² (0-speed rows: divided by 1)."""
    var = axis_variance(cov, tau)
    c = coef if tau.ndim == 1 else coef[:, None]
    vel = c[..., 1] + 2.0 * tau[..., None] * c[..., 2]
    speed2 = np.sum(vel * vel, axis=-1)
    along = np.sum(vel * vel * var, axis=-1) / np.where(speed2 > 0, speed2, 1.0)
    return var, speed2, along


def _perpendicular(var, speed2, along):
    return np.clip(np.sum(var, axis=-1) - np.where(speed2 > 0, along, 0.0), 0.0, None)


def _arrival(speed2, along):
    safe = np.where(speed2 > 0, speed2, 1.0)
    return np.where(speed2 > 0, np.sqrt(np.clip(along, 0.0, None) / safe), 0.0)


def perpendicular_variance(coef: np.ndarray, cov: np.ndarray | None, tau: np.ndarray
                           ) -> np.ndarray:
    """Total variance (m², the trace over the plane perpendicular to the predicted velocity)
    of the predicted position at ``tau`` (s since t_ref), ``(N,)`` or ``(N, K)``.

    ``coef`` ``(N, 3, 3)``, ``cov`` ``(N, 3, 3, 3)`` per-axis (the axes are independent in
    every estimator's covariance) or None (zero variance). A ball with this error passes the
    catch point at a perpendicular miss e with E|e|² = the returned value.
    """
    tau = np.asarray(tau, dtype=float)
    if cov is None:
        return np.zeros(tau.shape)
    return _perpendicular(*_along_split(coef, cov, tau))


#: 5-point Gauss-Hermite rule for E f(Z), Z ~ N(0, 1): (node, weight) pairs.
GAUSS_HERMITE = ((0.0, 0.5333333333333333),
                 (1.3556261799742658, 0.2220759220056126),
                 (-1.3556261799742658, 0.2220759220056126),
                 (2.8569700138728056, 0.011257411327720689),
                 (-2.8569700138728056, 0.011257411327720689))


def arrival_std(coef: np.ndarray, cov: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """``(N, K)`` s: sd of *when* the ball passes the predicted point at ``tau`` ``(N, K)``
    (the along-path position sd divided by the predicted speed; 0 where it does not move).
    ``coef`` ``(N, 3, 3)``, ``cov`` ``(N, 3, 3, 3)`` per axis."""
    _, speed2, along = _along_split(coef, cov, np.asarray(tau, dtype=float))
    return _arrival(speed2, along)


def perpendicular_and_arrival(coef: np.ndarray, cov: np.ndarray, tau: np.ndarray):
    """:func:`perpendicular_variance` and :func:`arrival_std` at once (one covariance
    propagation): ``(N, K)`` m² and ``(N, K)`` s."""
    var, speed2, along = _along_split(coef, cov, np.asarray(tau, dtype=float))
    return _perpendicular(var, speed2, along), _arrival(speed2, along)


def capture_probability(reach: np.ndarray, perp_var: np.ndarray) -> np.ndarray:
    """P(|e| <= reach) for a perpendicular miss e ~ N(0, (perp_var/2) I₂).

    Equals 1 - exp(-reach² / perp_var) (the Rayleigh distribution of |e|).

    ``reach`` (m): capture radius plus the correction the arm can still make; <= 0 gives 0.
    Zero variance gives 1 where reach > 0, and so does a subnormal one (no overflow warning).
    """
    reach = np.asarray(reach, dtype=float)
    r2 = np.where(reach > 0, reach * reach, 0.0)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        p = np.where(perp_var > 0, 1.0 - np.exp(-r2 / np.where(perp_var > 0, perp_var, 1.0)),
                     1.0)
    return np.where(reach > 0, p, 0.0)


def spare_time(point: np.ndarray, when: np.ndarray, ee: np.ndarray, t: float,
               v_ref: float) -> np.ndarray:
    """``(N,)`` s: time left at the catch instant ``when`` ``(N,)`` after a straight move from
    the end-effector ``ee`` ``(N, 3)`` to ``point`` ``(N, 3)`` m at ``v_ref`` m/s (for
    strategies without a reach-time model; may be negative)."""
    d = point - ee
    return (when - t) - np.sqrt(np.sum(d * d, axis=-1)) / v_ref


class CovarianceGate:
    """The covariance test, latched, batched over N trials (see the module docstring).

    ``confirm`` frames (default: half the SPEC §6 window, 3 at 30 Hz, 12 at 120 Hz).
    """

    def __init__(self, n: int, rate: float, *, v_ref: float, k: float = CONFIDENCE_K,
                 floor: float = STABLE_THRESHOLD, confirm: int | None = None):
        if not (np.isfinite(k) and k > 0 and np.isfinite(floor) and floor >= 0):
            raise ValueError(f"confidence k must be > 0 and floor >= 0 m, got {k!r}, {floor!r}")
        self.k, self.floor, self.v_ref = k, floor, v_ref
        self.confirm = confirm if confirm is not None else max(1, default_window(rate) // 2)
        self._count = np.zeros(n, dtype=np.int64)
        self.latched = np.zeros(n, dtype=bool)

    def update(self, prediction: Prediction, when: np.ndarray, ok: np.ndarray,
               slack: np.ndarray) -> np.ndarray:
        """Push this frame: catch instants ``when`` ``(N,)`` s (absolute) where ``ok``, the
        time to spare ``slack`` ``(N,)`` s; returns the latched go signal ``(N,)``."""
        tau = np.where(ok, when - prediction.t_ref, 0.0)
        spread = self.k * np.sqrt(perpendicular_variance(prediction.coef, prediction.cov, tau))
        allowance = self.floor + self.v_ref * np.clip(np.nan_to_num(slack), 0.0, None)
        good = ok & (spread <= allowance)
        self._count = np.where(good, self._count + 1, 0)
        self.latched |= self._count >= self.confirm
        return self.latched.copy()


class WaitGate:
    """Either test behind one call: ``update(prediction, point, when, ok, slack)`` -> go."""

    def __init__(self, stability: str, n: int, rate: float, *, v_ref: float,
                 stable_threshold: float = STABLE_THRESHOLD, stable_window: int | None = None):
        self.stability = check_stability(stability)
        if stability == "spread":
            self._tracker = StabilityTracker(n, stable_window or default_window(rate),
                                             stable_threshold)
            self._latched = np.zeros(n, dtype=bool)
        else:
            self._gate = CovarianceGate(n, rate, v_ref=v_ref, floor=stable_threshold,
                                        confirm=stable_window)

    def update(self, prediction: Prediction, point: np.ndarray, when: np.ndarray,
               ok: np.ndarray, slack: np.ndarray) -> np.ndarray:
        if self.stability == "spread":
            self._latched |= self._tracker.update(point, ok)
            return self._latched.copy()
        return self._gate.update(prediction, when, ok, slack)
