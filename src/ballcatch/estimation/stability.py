"""The stability criterion of SPEC §6: the predicted catch point has settled.

Stable when the catch point of each of the last ``window`` frames lies within
``threshold`` (m) of the current one; a frame without a catch point restarts
the count. Batched over N trials.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Defaults: 2 cm over 6 frames at 30 Hz (SPEC §6: 1–3 cm, N = 6–8 at 30 Hz);
#: the window scales with the frame rate so that it spans the same 0.2 s.
STABLE_THRESHOLD = 0.02
STABLE_WINDOW_AT_30HZ = 6


def default_window(rate: float) -> int:
    """Frames in the stability window at ``rate`` Hz (6 at 30 Hz, 24 at 120 Hz)."""
    return max(2, int(round(STABLE_WINDOW_AT_30HZ * rate / 30.0)))


@dataclass
class StabilityTracker:
    """Ring buffer of the last ``window`` catch points per trial."""

    n: int
    window: int
    threshold: float = STABLE_THRESHOLD

    def __post_init__(self) -> None:
        if self.window < 1:
            raise ValueError(f"stability window must be >= 1 frame, got {self.window}")
        if not self.threshold > 0:
            raise ValueError(f"stability threshold must be > 0 m, got {self.threshold}")
        self._buf = np.zeros((self.n, self.window, 3))
        self._count = np.zeros(self.n, dtype=np.int64)
        self._head = 0

    def update(self, point: np.ndarray, ok: np.ndarray) -> np.ndarray:
        """Push this frame's catch points ``(N, 3)`` (where ``ok``); return ``stable`` ``(N,)``."""
        self._buf[:, self._head] = np.where(ok[:, None], point, 0.0)
        self._head = (self._head + 1) % self.window
        self._count = np.where(ok, self._count + 1, 0)
        d = self._buf - point[:, None, :]
        spread = np.sqrt(np.max(d[..., 0] ** 2 + d[..., 1] ** 2 + d[..., 2] ** 2, axis=1))
        return ok & (self._count >= self.window) & (spread < self.threshold)
