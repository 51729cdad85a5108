"""Linear interpolation s(t) = s0 + (t - t0)(s1 - s0)/(t1 - t0) (SPEC §8).

The velocity is (s1 - s0)/T on the whole interval and the acceleration 0: the
velocity jumps at both ends are impulses the model does not represent.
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


@dataclass(frozen=True)
class LinearTrajectory:
    """Constant-velocity motion from ``q0`` to ``qf`` ``(n,)`` rad in ``duration`` s."""

    q0: np.ndarray
    qf: np.ndarray
    duration: float

    @property
    def n_joints(self) -> int:
        return self.q0.shape[0]

    def sample(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(pos, vel, acc)`` at times ``t`` ``(...,)`` s, each ``(..., n)``; t clamped."""
        t = clamp_times(t, self.duration)[..., None]
        delta = self.qf - self.q0
        if self.duration == 0.0:  # zero displacement planned from limits
            pos = np.broadcast_to(self.q0, t.shape[:-1] + self.q0.shape).copy()
            return pos, np.zeros_like(pos), np.zeros_like(pos)
        pos = self.q0 + t / self.duration * delta
        vel = np.broadcast_to(delta / self.duration, pos.shape).copy()
        return pos, vel, np.zeros_like(pos)

    def peaks(self) -> tuple[np.ndarray, np.ndarray]:
        """Max |velocity| = |Δq|/T and max |acceleration| = 0, each ``(n,)``."""
        if self.duration == 0.0:
            return np.zeros(self.n_joints), np.zeros(self.n_joints)
        return np.abs(self.qf - self.q0) / self.duration, np.zeros(self.n_joints)


@dataclass(frozen=True)
class LinearPlanner:
    """Linear interpolation over ``duration`` s, or in the least time under ``vmax``.

    ``vmax``: scalar or ``(n,)`` rad/s; the duration is then max_i |Δq_i|/vmax_i
    (the slowest joint sets it; all joints arrive together).
    """

    duration: float | None = None
    vmax: ArrayLike | None = None

    name: ClassVar[str] = "linear"
    accepts_boundary_rates: ClassVar[bool] = False

    def __post_init__(self) -> None:
        if (self.duration is None) == (self.vmax is None):
            raise ValueError("linear planner: give exactly one of duration or vmax")
        if self.duration is not None:
            object.__setattr__(self, "duration", positive_scalar("duration", self.duration))

    def plan(self, q0, qf, *, v0=None, vf=None, a0=None, af=None) -> LinearTrajectory:
        require_rest(self.name, v0=v0, vf=vf, a0=a0, af=af)
        q0 = joint_vector("q0", q0)
        qf = joint_vector("qf", qf, q0.size)
        if self.duration is not None:
            return LinearTrajectory(q0, qf, self.duration)
        vmax = positive_vector("vmax", self.vmax, q0.size)
        return LinearTrajectory(q0, qf, float(np.max(np.abs(qf - q0) / vmax)))
