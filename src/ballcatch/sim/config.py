"""Parameters of a simulation: what stays the same across a batch, and the per-trial arrays."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from ballcatch.control.velocity import VelocityController
from ballcatch.perception.measurement import PerceptionModel
from ballcatch.robot.arm import CYTON_3DOF, ArmModel
from ballcatch.throws.drag import DragModel, drag_model
from ballcatch.throws.projectile import G

#: Physics step (s) of the catch monitor.
PHYSICS_STEP = 1e-3
#: Default capture radius (m): caught when the ball centre comes this close to the end-effector.
CAPTURE_RADIUS = 0.01


class CatchRule(str, enum.Enum):
    """How "caught" is decided (SPEC §7)."""

    CONTINUOUS = "continuous"  # closest approach over every 1 ms physics step
    FRAME = "frame"  # only at camera frame instants (the source study's check)


@dataclass(frozen=True)
class SimConfig:
    """Everything shared by the trials of one batch.

    ``strategy`` and ``timing`` name a registered strategy; ``strategy_params``
    are its keyword parameters (e.g. ``{"height": 0.1773}``). ``motion`` is how
    the arm follows the target: ``velocity`` (the source's velocity control) or
    a joint planner (``trapezoid``, ``quintic``, ``ruckig``; see :mod:`ballcatch.sim.motion`).
    ``drag``: None for the drag-free parabola (the reference model), or a ball
    with quadratic air drag (a :class:`~ballcatch.throws.drag.DragModel` or a
    preset name, ``"tennis"`` / ``"foam"``). ``t_max`` (s) caps
    a trial whose ball never reaches the floor.
    """

    strategy: str = "closest-point"
    timing: str = "at-once"
    strategy_params: tuple[tuple[str, object], ...] = ()
    estimator: str = "ls"
    perception: PerceptionModel = field(default_factory=PerceptionModel)
    controller: VelocityController = field(default_factory=VelocityController)
    motion: str = "velocity"
    drag: DragModel | None = None
    arm: ArmModel = CYTON_3DOF
    capture_radius: float = CAPTURE_RADIUS
    catch_rule: CatchRule = CatchRule.CONTINUOUS
    physics_step: float = PHYSICS_STEP
    t_max: float = 3.0
    g: float = G

    def __post_init__(self) -> None:
        if not (np.isfinite(self.capture_radius) and self.capture_radius > 0):
            raise ValueError(f"capture radius must be > 0 m, got {self.capture_radius!r}")
        if not (np.isfinite(self.t_max) and self.t_max > 0):
            raise ValueError(f"t_max must be > 0 s, got {self.t_max!r}")
        object.__setattr__(self, "catch_rule", CatchRule(self.catch_rule))
        from ballcatch.sim.motion import MOTIONS

        if self.drag is not None:
            object.__setattr__(self, "drag", drag_model(self.drag))
        if self.motion not in MOTIONS:
            raise ValueError(f"unknown motion {self.motion!r}; valid: {', '.join(MOTIONS)}")
        if isinstance(self.strategy_params, dict):
            object.__setattr__(self, "strategy_params", tuple(sorted(self.strategy_params.items())))


@dataclass(frozen=True, eq=False)
class TrialBatch:
    """Per-trial inputs, stacked: N trials.

    ``p0`` ``(N, 3)`` m and ``v`` ``(N, 3)`` m/s: release state (world).
    ``q0`` ``(N, 3)`` rad: start pose. ``max_speed`` ``(N, 3)`` rad/s: speed limits.
    ``noise`` ``(N,)`` m: per-axis measurement sigma. ``seed`` ``(N,)`` uint64.
    """

    p0: np.ndarray
    v: np.ndarray
    q0: np.ndarray
    max_speed: np.ndarray
    noise: np.ndarray
    seed: np.ndarray

    def __post_init__(self) -> None:
        n = np.asarray(self.p0).shape[0]
        shapes = {"p0": (n, 3), "v": (n, 3), "q0": (n, 3), "max_speed": (n, 3), "noise": (n,),
                  "seed": (n,)}
        for name, shape in shapes.items():
            a = np.asarray(getattr(self, name), dtype=np.uint64 if name == "seed" else float)
            if a.shape != shape:
                a = np.broadcast_to(a, shape).copy()
            if name != "seed" and not np.all(np.isfinite(a)):
                raise ValueError(f"TrialBatch.{name} must be finite")
            object.__setattr__(self, name, a)
        if np.any(self.max_speed <= 0) or np.any(self.noise < 0):
            raise ValueError("TrialBatch: speed limits must be > 0 and noise >= 0")

    def __len__(self) -> int:
        return self.p0.shape[0]

    def subset(self, index) -> TrialBatch:
        return TrialBatch(*(getattr(self, f)[index] for f in
                            ("p0", "v", "q0", "max_speed", "noise", "seed")))

    @classmethod
    def concat(cls, batches: list[TrialBatch]) -> TrialBatch:
        return cls(*(np.concatenate([getattr(b, f) for b in batches]) for f in
                     ("p0", "v", "q0", "max_speed", "noise", "seed")))
