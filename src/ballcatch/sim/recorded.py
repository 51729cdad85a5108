"""Recorded flights in the simulator: the strategies meet real flights, jitter and releases.

One flight of a :class:`~ballcatch.throws.recorded.RecordedFlights` set (our frame:
gravity −z) becomes one simulated trial:

* **placement**: a rotation about z turning the flight's horizontal velocity at
  its first sample to −y (the thrower on +y, SPEC §2), then a translation putting
  the fitted path's position at the flight's last sample at ``end`` (default
  (0, 0, 0.1773) m: above the robot's base at the study's catch height) — the
  recording's origin means nothing to our robot;
* **ball truth**: the dragged-ball fit of the flight (p0, v0 at its first
  sample, its own k as a :class:`~ballcatch.throws.drag.DragModel`), placed; the
  trial's t = 0 is the flight's first sample (the detected release);
* **measurements** (:meth:`RecordedTrial.measurements`, the simulator's
  ``measurements=`` hook): at each camera frame, the recorded samples not yet
  delivered whose time since the first sample is at or before the frame time
  (placed; plus Gaussian ``noise`` if asked), else no measurement. The camera
  rate is the recording's median rate, so the frames see the recorded samples
  with their recorded spacing, gaps and release phase, each delivered up to one
  frame late (the simulator's frames are on a fixed clock) but with its **own
  recorded time stamp**, which the estimator receives (so it meets the
  recording's receive-time jitter). When several samples arrive within one frame
  (jittered stamps bunch), the frame delivers all of them, in time order (the
  pipeline's sample slots); before 2026-12-18 only the newest was, and 22 of the 246
  samples of the 14 shared-bag flights were lost.

The replay test checks that the simulator's true ball equals the recorded
samples to within the fit residual. The study over a whole set, with each flight's
feasibility bound, is :mod:`ballcatch.study.recorded`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ballcatch.strategies.predictive import STUDY_HEIGHT
from ballcatch.throws.drag import DragModel
from ballcatch.throws.flight_fit import integrate
from ballcatch.throws.projectile import G
from ballcatch.throws.recorded import RecordedFlights

#: Default end point (m, world) of a placed flight.
END = (0.0, 0.0, STUDY_HEIGHT)
_TENNIS_RADIUS = 0.0335


def drag_ball(k: float) -> DragModel | None:
    """A ball with drag constant ``k`` (1/m): the tennis ball's size and Cd, the mass that
    gives k (None for k = 0: the drag-free parabola)."""
    if not (math.isfinite(k) and k >= 0):
        raise ValueError(f"drag constant must be >= 0 1/m, got {k!r}")
    if k == 0:
        return None
    probe = DragModel(mass=1.0, radius=_TENNIS_RADIUS)
    return DragModel(mass=probe.k / k, radius=_TENNIS_RADIUS)


@dataclass(frozen=True, eq=False)
class RecordedTrial:
    """A placed flight: release ``p0`` (3,) m, ``v0`` (3,) m/s (world, t = 0 at the first
    sample), ``ball`` (DragModel or None), ``tau`` (M,) s and ``samples`` (M, 3) m (placed),
    the recording's median ``rate`` (Hz) and the fit residual ``rms`` (m)."""

    p0: np.ndarray
    v0: np.ndarray
    ball: DragModel | None
    tau: np.ndarray
    samples: np.ndarray
    rate: float
    rms: float

    def truth(self, tau: np.ndarray) -> np.ndarray:
        """The placed fitted path ``(M, 3)`` m at ``tau`` ``(M,)`` s (>= 0, increasing)."""
        k = 0.0 if self.ball is None else self.ball.k
        return integrate(self.p0[None], self.v0[None], np.array([k]),
                         np.array([[0.0, 0.0, -G]]), np.asarray(tau, float), step=1e-3)[0]

    def measurements(self, noise: float = 0.0, seed: int = 0):
        """The simulator's ``measurements(k, t, truth)`` hook for this trial (N = 1)."""
        rng = np.random.default_rng(seed)
        state = {"next": 0}

        def measure(k: int, t: float, truth: np.ndarray):
            j = int(np.searchsorted(self.tau, t + 1e-9, side="right")) - 1
            first = state["next"]
            if j < first:
                return np.full((1, 3), np.nan), np.zeros(1, bool), np.array([t])
            state["next"] = j + 1
            p = self.samples[first:j + 1]  # every sample since the last frame, in order
            if noise > 0:
                p = p + rng.normal(0.0, noise, p.shape)
            if j == first:
                return p, np.ones(1, bool), self.tau[j:j + 1].copy()
            return p[None], np.ones((1, j + 1 - first), bool), self.tau[None, first:j + 1].copy()

        return measure


def recorded_trial(flights: RecordedFlights, i: int, end=END) -> RecordedTrial:
    """Flight ``i`` of a throw set, placed (module docstring)."""
    if not 0 <= i < len(flights):
        raise ValueError(f"flight index {i} out of range (the set has {len(flights)})")
    t, xyz = flights.flight(i)
    tau = t - t[0]
    v0 = flights.v0[i]
    heading = math.atan2(v0[1], v0[0])
    a = -math.pi / 2 - heading  # turn the horizontal velocity to -y
    rz = np.array([[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0],
                   [0.0, 0.0, 1.0]])
    k = float(flights.k[i])
    p_end = integrate(flights.p0[i][None], v0[None], np.array([k]),
                      np.array([[0.0, 0.0, -G]]), tau[-1:], step=1e-3)[0, 0]
    shift = np.asarray(end, float) - rz @ p_end
    diffs = np.diff(t)
    return RecordedTrial(p0=rz @ flights.p0[i] + shift, v0=rz @ v0, ball=drag_ball(k), tau=tau,
                         samples=xyz @ rz.T + shift, rate=float(1.0 / np.median(diffs)),
                         rms=float(flights.rms[i]))
