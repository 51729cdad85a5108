"""Ball-path estimators behind one interface (SPEC §6), with a registry."""

from collections.abc import Callable

from ballcatch.estimation.base import Estimator, Prediction
from ballcatch.estimation.least_squares import LeastSquares
from ballcatch.estimation.stability import (
    STABLE_THRESHOLD,
    STABLE_WINDOW_AT_30HZ,
    StabilityTracker,
    default_window,
)

#: Estimator factories by name.
ESTIMATORS: dict[str, Callable[[], Estimator]] = {
    "ls": lambda: LeastSquares(),
    "ls-g": lambda: LeastSquares(g_known=True),
}


def make_estimator(name: str) -> Estimator:
    try:
        return ESTIMATORS[name]()
    except KeyError:
        raise ValueError(f"unknown estimator {name!r}; valid: {', '.join(ESTIMATORS)}") from None


__all__ = [
    "ESTIMATORS", "Estimator", "LeastSquares", "Prediction", "STABLE_THRESHOLD",
    "STABLE_WINDOW_AT_30HZ", "StabilityTracker", "default_window", "make_estimator",
]
