"""Kinematic limits for planning, taken from an :class:`~ballcatch.robot.ArmModel` or given."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ballcatch.planning.base import joint_vector, positive_vector
from ballcatch.robot.arm import ArmModel

_LIMIT_NAMES = {"vmax": "velocity", "amax": "acceleration", "jmax": "jerk"}


@dataclass(frozen=True)
class JointLimits:
    """Per-joint limits, each ``(n,)``: ``vmax`` rad/s, ``amax`` rad/s², ``jmax`` rad/s³,
    ``q_min``/``q_max`` rad. ``None`` means "not limited" (not allowed where a
    planner needs the limit: see :meth:`require`)."""

    vmax: np.ndarray
    amax: np.ndarray | None = None
    jmax: np.ndarray | None = None
    q_min: np.ndarray | None = None
    q_max: np.ndarray | None = None
    source: str = "given"

    def __post_init__(self) -> None:
        n = np.asarray(self.vmax, dtype=float).reshape(-1).size
        for name in ("vmax", "amax", "jmax"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, positive_vector(name, value, n))
        for name in ("q_min", "q_max"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, joint_vector(name, value, n))
        if (self.q_min is None) != (self.q_max is None):
            raise ValueError("JointLimits: give both q_min and q_max, or neither")
        if self.q_min is not None and np.any(self.q_min >= self.q_max):
            raise ValueError("JointLimits: every q_min must be below q_max")

    @property
    def n_joints(self) -> int:
        return self.vmax.size

    @classmethod
    def from_arm(cls, arm: ArmModel, *, position_limits: bool = True) -> JointLimits:
        """The arm's speed (and, if set, acceleration/jerk and position) limits."""
        return cls(
            vmax=arm.max_speed, amax=arm.max_accel, jmax=arm.max_jerk,
            q_min=arm.q_min if position_limits else None,
            q_max=arm.q_max if position_limits else None,
            source=f"arm {arm.name!r}",
        )

    def require(self, *names: str, who: str) -> None:
        """Raise a ``ValueError`` naming every limit in ``names`` that is missing."""
        missing = [n for n in names if getattr(self, n) is None]
        if missing:
            what = ", ".join(f"{n} ({_LIMIT_NAMES[n]})" for n in missing)
            hint = ""
            if self.source.startswith("arm"):
                hint = (f"; {self.source} has none (the thesis-faithful preset): use "
                        "CYTON_3DOF_REALISTIC or an ArmModel with max_accel/max_jerk")
            raise ValueError(f"{who} needs finite limits; missing {what}{hint}")
