"""Trapezoidal velocity profile, rest to rest (SPEC §8).

Each joint accelerates at constant α for t_a, cruises at V, and decelerates at
−α for t_a, arriving at q_F at t_f:

    0 ≤ t < t_a:           q = q0 + α t²/2
    t_a ≤ t ≤ t_f − t_a:   q = q0 + V (t − t_a/2)
    t_f − t_a < t ≤ t_f:   q = q_F − α (t_f − t)²/2,      α = V / t_a,  Δq = V (t_f − t_a)

Feasible iff |Δq|/t_f < |V| ≤ 2|Δq|/t_f (equivalently 0 < t_a ≤ t_f/2; V at the
upper bound is the triangular profile). Three ways to fix the free parameter:

* ``duration`` + ``ta``: V = Δq/(t_f − t_a) (the source's reference example
  q0 = 0, q_F = 1 rad, t_f = 1 s, t_a = 0.3 s gives V = 1/0.7 rad/s, α = V/0.3);
* ``duration`` + ``cruise_speed`` |V|: t_a = t_f − |Δq|/|V|;
* ``vmax`` + ``amax`` (optionally a longer ``duration``): the time-optimal
  profile of each joint; the slowest joint sets t_f and the others are
  synchronised to it (``sync="time"``: each joint keeps its own α = amax and
  lowers its V; ``sync="phase"``: all joints share t_a, so the path is a
  straight line in joint space, possibly a little slower).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike

from ballcatch.planning.base import (
    clamp_times,
    joint_vector,
    positive_scalar,
    positive_vector,
    require_rest,
)

SYNC_MODES = ("time", "phase")


@dataclass(frozen=True)
class TrapezoidTrajectory:
    """Per-joint trapezoids from ``q0`` to ``qf`` ``(n,)`` rad in ``duration`` s.

    ``ta`` ``(n,)`` s: acceleration times; ``cruise_velocity`` ``(n,)`` rad/s: signed V.
    """

    q0: np.ndarray
    qf: np.ndarray
    duration: float
    ta: np.ndarray
    cruise_velocity: np.ndarray

    @property
    def n_joints(self) -> int:
        return self.q0.shape[0]

    @property
    def acceleration(self) -> np.ndarray:
        """Signed α = V/t_a ``(n,)`` rad/s² (0 for joints that do not move)."""
        return np.divide(self.cruise_velocity, self.ta,
                         out=np.zeros_like(self.ta), where=self.ta > 0)

    def sample(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(pos, vel, acc)`` at times ``t`` ``(...,)`` s, each ``(..., n)``; t clamped."""
        t = clamp_times(t, self.duration)[..., None]
        tf, ta, V, alpha = self.duration, self.ta, self.cruise_velocity, self.acceleration
        rise, fall = t < ta, t > tf - ta
        rem = tf - t
        cruise = self.q0 + V * (t - 0.5 * ta)
        pos = np.where(rise, self.q0 + 0.5 * alpha * t * t,
                       np.where(fall, self.qf - 0.5 * alpha * rem * rem, cruise))
        vel = np.where(rise, alpha * t, np.where(fall, alpha * rem, V))
        acc = np.where(rise, alpha, np.where(fall, -alpha, 0.0))
        acc = np.broadcast_to(acc, pos.shape).copy()
        return pos, vel, acc

    def peaks(self) -> tuple[np.ndarray, np.ndarray]:
        """Max |velocity| = |V| and max |acceleration| = |α|, each ``(n,)``."""
        return np.abs(self.cruise_velocity), np.abs(self.acceleration)


def minimum_time(dq: np.ndarray, vmax: np.ndarray, amax: np.ndarray) -> np.ndarray:
    """Time-optimal rest-to-rest duration ``(n,)`` s of displacements |dq| ``(n,)`` rad.

    Trapezoid when |dq| ≥ vmax²/amax (t_f = |dq|/vmax + vmax/amax), otherwise
    triangular (t_f = 2·sqrt(|dq|/amax)).
    """
    dq = np.abs(dq)
    full = dq >= vmax * vmax / amax
    return np.where(full, dq / vmax + vmax / amax, 2.0 * np.sqrt(dq / amax))


def cruise_speed_for(dq: np.ndarray, duration: float, amax: np.ndarray) -> np.ndarray:
    """Smallest |V| ``(n,)`` that covers |dq| in ``duration`` accelerating at ``amax``.

    Root of V²/amax − V·t_f + |dq| = 0, written without cancellation:
    V = 2|dq| / (t_f + sqrt(t_f² − 4|dq|/amax)). Requires t_f ≥ the minimum time.
    """
    dq = np.abs(dq)
    disc = np.maximum(duration * duration - 4.0 * dq / amax, 0.0)
    return 2.0 * dq / (duration + np.sqrt(disc))


@dataclass(frozen=True)
class TrapezoidPlanner:
    """Rest-to-rest trapezoidal velocity planner; see the module docstring for the forms.

    ``duration`` t_f (s), ``ta`` t_a (s), ``cruise_speed`` |V| (rad/s, scalar or
    ``(n,)``; joints that do not move ignore it), ``vmax`` (rad/s) and ``amax``
    (rad/s²) scalars or ``(n,)``, ``sync`` one of :data:`SYNC_MODES`.
    """

    duration: float | None = None
    ta: float | None = None
    cruise_speed: ArrayLike | None = None
    vmax: ArrayLike | None = None
    amax: ArrayLike | None = None
    sync: str = "time"

    name: ClassVar[str] = "trapezoid"
    accepts_boundary_rates: ClassVar[bool] = False

    def __post_init__(self) -> None:
        given = {k for k in ("duration", "ta", "cruise_speed", "vmax", "amax")
                 if getattr(self, k) is not None}
        forms = ({"duration", "ta"}, {"duration", "cruise_speed"}, {"vmax", "amax"},
                 {"vmax", "amax", "duration"})
        if given not in forms:
            raise ValueError(
                "trapezoid planner: give (duration, ta), (duration, cruise_speed) or "
                f"(vmax, amax[, duration]); got {sorted(given) or 'nothing'}"
            )
        if self.sync not in SYNC_MODES:
            raise ValueError(
                f"trapezoid planner: sync must be one of {SYNC_MODES}, got {self.sync!r}")
        if self.duration is not None:
            object.__setattr__(self, "duration", positive_scalar("duration", self.duration))
        if self.ta is not None:
            assert self.duration is not None  # the (duration, ta) form
            ta = float(self.ta)
            if not np.isfinite(ta) or ta <= 0:
                raise ValueError(f"trapezoid: ta must be a finite number > 0, got {self.ta!r}")
            if ta > self.duration / 2:
                raise ValueError(
                    f"trapezoid infeasible: ta = {ta:g} s exceeds tf/2 = {self.duration / 2:g} s "
                    "(the bound |V| <= 2|qF - q0|/tf)"
                )
            object.__setattr__(self, "ta", ta)

    def plan(self, q0, qf, *, v0=None, vf=None, a0=None, af=None) -> TrapezoidTrajectory:
        require_rest(self.name, v0=v0, vf=vf, a0=a0, af=af)
        q0 = joint_vector("q0", q0)
        n = q0.size
        qf = joint_vector("qf", qf, n)
        dq = qf - q0
        moving = dq != 0
        if self.ta is not None:
            assert self.duration is not None
            tf, ta = self.duration, np.full(n, self.ta)
            return TrapezoidTrajectory(q0, qf, tf, ta, dq / (tf - self.ta))
        if self.cruise_speed is not None:
            return self._from_cruise_speed(q0, qf, dq, moving)
        return self._from_limits(q0, qf, dq, moving)

    def _from_cruise_speed(self, q0, qf, dq, moving) -> TrapezoidTrajectory:
        assert self.duration is not None and self.cruise_speed is not None
        n, tf = q0.size, self.duration
        speed = np.abs(joint_vector("cruise_speed", self.cruise_speed, n))
        lower, upper = np.abs(dq) / tf, 2 * np.abs(dq) / tf
        for j in np.flatnonzero(moving):
            if speed[j] <= lower[j]:
                raise ValueError(
                    f"trapezoid infeasible for joint {j}: cruise speed |V| = {speed[j]:g} rad/s "
                    f"must be > |qF - q0|/tf = {lower[j]:g} rad/s (lower bound: the motion "
                    "would not finish in tf)"
                )
            if speed[j] > upper[j] * (1 + 1e-12):
                raise ValueError(
                    f"trapezoid infeasible for joint {j}: cruise speed |V| = {speed[j]:g} rad/s "
                    f"must be <= 2|qF - q0|/tf = {upper[j]:g} rad/s (upper bound: the "
                    "triangular profile)"
                )
        safe = np.where(moving, speed, 1.0)
        ta = np.where(moving, np.minimum(tf - np.abs(dq) / safe, tf / 2), tf / 2)
        return TrapezoidTrajectory(q0, qf, tf, ta, np.where(moving, np.sign(dq) * speed, 0.0))

    def _from_limits(self, q0, qf, dq, moving) -> TrapezoidTrajectory:
        n = q0.size
        vmax = positive_vector("vmax", self.vmax, n)
        amax = positive_vector("amax", self.amax, n)
        if self.sync == "phase" and np.any(moving):
            # One profile for s in [0, 1]; joint j moves dq_j * s(t).
            s_v = float(np.min(vmax[moving] / np.abs(dq[moving])))
            s_a = float(np.min(amax[moving] / np.abs(dq[moving])))
            t_min = float(minimum_time(np.ones(1), np.array([s_v]), np.array([s_a]))[0])
            tf = self._stretch(t_min)
            s_speed = float(cruise_speed_for(np.ones(1), tf, np.array([s_a]))[0])
            ta = np.full(n, s_speed / s_a)
            return TrapezoidTrajectory(q0, qf, tf, ta, dq * s_speed)
        t_min = float(np.max(minimum_time(dq, vmax, amax), initial=0.0))
        tf = self._stretch(t_min)
        if tf == 0.0:
            return TrapezoidTrajectory(q0, qf, 0.0, np.zeros(n), np.zeros(n))
        speed = cruise_speed_for(dq, tf, amax)
        ta = np.where(moving, speed / amax, tf / 2)
        return TrapezoidTrajectory(q0, qf, tf, ta, np.sign(dq) * speed)

    def _stretch(self, t_min: float) -> float:
        if self.duration is None:
            return t_min
        if self.duration < t_min * (1 - 1e-12):
            raise ValueError(
                f"trapezoid infeasible: duration {self.duration:g} s is shorter than the "
                f"minimum {t_min:g} s that vmax/amax allow"
            )
        return self.duration
