"""The estimator registry: a name + keyword parameters -> a constructed estimator.

``make_estimator("kf", sigma=0.02)``, ``make_estimator("ekf-drag", k=0.03, gate=True)``,
``make_estimator("auto", gravity=(0, -9.81, 0))``. Every entry is a factory
taking keyword parameters only; the entry's name fixes some of them (``kf+gate``
is ``kf`` with ``gate=True``), the caller may give any other parameter of the
class (or override the fixed ones). Every factory takes ``gravity`` (3,) m/s²
in the data's frame (default (0, 0, −9.81)): its norm becomes the estimator's
``g``, and a direction other than −z runs it in a gravity-aligned frame
(:class:`~ballcatch.estimation.frame.GravityFrame`). ``g=`` itself is refused
(give ``gravity=``).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial

import numpy as np

from ballcatch.estimation.auto import AUTO_CANDIDATES, AutoEstimator
from ballcatch.estimation.base import Estimator
from ballcatch.estimation.batch_drag import BatchDragFit
from ballcatch.estimation.drag import DragFilter
from ballcatch.estimation.frame import (
    DEFAULT_GRAVITY,
    GravityFrame,
    gravity_vector,
    is_default_direction,
)
from ballcatch.estimation.gating import RESTART_AFTER, Gated, gate_probability
from ballcatch.estimation.kalman import KalmanFilter
from ballcatch.estimation.least_squares import LeastSquares
from ballcatch.estimation.rls import RecursiveLeastSquares
from ballcatch.registry import build
from ballcatch.throws.drag import BALLS

#: Prior of the adaptive drag filter: k's mean and std (1/m) span 0–3.5x the
#: tennis preset at about 2 sigma (real balls: about 1–2.4x tennis, issue 13).
ADAPT_K = 1.5 * BALLS["tennis"].k
ADAPT_K_STD = 1.0 * BALLS["tennis"].k


def _least_squares(*, g: float, g_known: bool = False, gate=None, sigma: float | None = None,
                   restart_after: int | None = RESTART_AFTER, **params) -> Estimator:
    """``LeastSquares`` — behind a :class:`Gated` wrapper when ``gate`` is set."""
    est = LeastSquares(g_known=g_known, g=g, **params)
    if gate_probability(gate) is None:
        if sigma is not None:
            raise ValueError("sigma only applies to a gated least-squares fit (gate=True)")
        return est
    return Gated(est, gate, sigma=sigma, restart_after=restart_after)


def _named(factory: Callable[..., Estimator], name: str) -> Callable[..., Estimator]:
    def build(**params) -> Estimator:
        est = factory(**params)
        est.name = name
        return est
    return build


def _auto(*, g: float, candidates: tuple[str, ...] = AUTO_CANDIDATES, **params) -> Estimator:
    gravity = (0.0, 0.0, -g)
    return AutoEstimator({c: make_estimator(c, gravity=gravity) for c in candidates}, **params)


#: Inner factories by name; each takes ``g`` (m/s², along −z) and keyword parameters.
_FACTORIES: dict[str, Callable[..., Estimator]] = {
    "ls": _least_squares,
    "ls-g": partial(_least_squares, g_known=True),
    "rls": RecursiveLeastSquares,
    "rls-g": partial(RecursiveLeastSquares, g_known=True),
    "rls-f0.98": partial(RecursiveLeastSquares, forgetting=0.98),
    "kf": KalmanFilter,
    # No process noise: the drag-free model is exact, so q only costs accuracy (issue 15).
    "kf-q0": _named(partial(KalmanFilter, process_noise=0.0), "kf-q0"),
    "ekf-drag": partial(DragFilter, "tennis"),
    "ekf-drag-k": partial(DragFilter, "tennis", estimate_k=True),
    "ekf-drag-foam": partial(DragFilter, "foam"),
    # Starts from the first 3-sample fit, as least squares does (one frame earlier).
    "ekf-drag-s3": partial(DragFilter, "tennis", min_samples=3),
    # Adapts k to the ball: a wide prior around 1.5x tennis (module constants).
    "ekf-drag-adapt": _named(partial(DragFilter, "tennis", estimate_k=True, k=ADAPT_K,
                                     k_std=ADAPT_K_STD), "ekf-drag-adapt"),
    "ls+gate": partial(_least_squares, gate=True),
    "ls-g+gate": partial(_least_squares, g_known=True, gate=True),
    "rls+gate": partial(RecursiveLeastSquares, gate=True),
    "kf+gate": partial(KalmanFilter, gate=True),
    "ekf-drag+gate": partial(DragFilter, "tennis", gate=True),
    "ekf-drag-k+gate": partial(DragFilter, "tennis", estimate_k=True, gate=True),
    "ekf-drag-adapt+gate": _named(partial(DragFilter, "tennis", estimate_k=True, k=ADAPT_K,
                                          k_std=ADAPT_K_STD, gate=True), "ekf-drag-adapt+gate"),
    # Windowed Gauss–Newton fit of (p, v, log k): capture times, release trimming, k prior.
    "batch-drag": BatchDragFit,
    # Runs a bank of candidates and predicts with the one that has predicted best so far.
    "auto": _named(_auto, "auto"),
}


def _factory(name: str) -> Callable[..., Estimator]:
    inner = _FACTORIES[name]

    def build(*, gravity=DEFAULT_GRAVITY, **params) -> Estimator:
        if "g" in params:
            raise ValueError("give the gravity vector gravity=(gx, gy, gz) m/s², not g")
        gv = gravity_vector(gravity)
        try:
            est = inner(g=float(np.linalg.norm(gv)), **params)
        except TypeError as exc:  # an unknown keyword
            raise ValueError(f"estimator {name!r}: {exc}") from None
        return est if is_default_direction(gv) else GravityFrame(est, gv)

    build.__name__ = f"make_{name}"
    return build


#: Estimator factories by name: ``ESTIMATORS[name](**params)`` -> a new estimator.
ESTIMATORS: dict[str, Callable[..., Estimator]] = {name: _factory(name) for name in _FACTORIES}


def make_estimator(name: str, **params) -> Estimator:
    """A new estimator: registered ``name`` with keyword ``params`` (module docstring); an
    unknown name or parameter is a one-line ValueError (:func:`ballcatch.registry.build`)."""
    return build("estimator", ESTIMATORS, name, **params)
