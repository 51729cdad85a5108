"""Interfaces shared by the joint-space planners (SPEC §8).

Two families, one Protocol each:

* :class:`Planner` (offline, point to point): ``plan(q0, qf, ...)`` returns a
  :class:`JointTrajectory` whose ``sample(t)`` gives positions, velocities and
  accelerations of every joint at the times ``t``.
* :class:`OnlinePlanner` (every control frame): ``step(q, qd, qdd, target_q,
  target_qd)`` returns the next joint state as a :class:`PlanStep` with a
  :class:`PlanStatus`; errors inside the loop are statuses, never exceptions.

Joint vectors are ``(n,)`` arrays, rad (``n`` joints, any ``n >= 1``; the arm
has 3); velocities rad/s, accelerations rad/s², jerks rad/s³; times s.
"""

from __future__ import annotations

import enum
from typing import ClassVar, NamedTuple, Protocol, runtime_checkable

import numpy as np


class PlanStatus(enum.IntEnum):
    """Outcome of one online planning step (an int so a batch is an int array)."""

    WORKING = 0  # moving towards the target
    FINISHED = 1  # the returned state is the target state
    INVALID_INPUT = 2  # non-finite state/target or target velocity over the limit
    CALCULATION_ERROR = 3  # the solver failed; the previous plan was continued

    @property
    def ok(self) -> bool:
        return self in (PlanStatus.WORKING, PlanStatus.FINISHED)


class PlanStep(NamedTuple):
    """The joint state commanded for the end of the control period.

    ``q``, ``qd``, ``qdd``: ``(dofs,)`` (or ``(N, dofs)`` for a batch), rad, rad/s,
    rad/s². ``status``: a :class:`PlanStatus` (an ``(N,)`` int array for a batch).
    Unpacks as ``q, qd, qdd, status = planner.step(...)``.
    """

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    status: PlanStatus | np.ndarray


@runtime_checkable
class JointTrajectory(Protocol):
    """A planned joint motion over ``[0, duration]`` s."""

    @property
    def duration(self) -> float: ...

    @property
    def n_joints(self) -> int: ...

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(pos, vel, acc)`` at times ``t`` ``(...,)`` s, each ``(..., n_joints)``.

        Times outside ``[0, duration]`` are clamped to it (the boundary state).
        """
        ...

    def peaks(self) -> tuple[np.ndarray, np.ndarray]:
        """Max |velocity| (rad/s) and max |acceleration| (rad/s²) over the motion, ``(n,)`` each."""
        ...


@runtime_checkable
class Planner(Protocol):
    """A point-to-point joint-space planner (parameters frozen at construction)."""

    name: ClassVar[str]
    #: False when the planner only accepts v0 = vf = a0 = af = 0 (rest to rest).
    accepts_boundary_rates: ClassVar[bool]

    def plan(
        self,
        q0: np.ndarray,
        qf: np.ndarray,
        *,
        v0: np.ndarray | None = None,
        vf: np.ndarray | None = None,
        a0: np.ndarray | None = None,
        af: np.ndarray | None = None,
    ) -> JointTrajectory:
        """Trajectory from ``q0`` to ``qf`` ``(n,)`` rad with optional boundary rates ``(n,)``."""
        ...


@runtime_checkable
class OnlinePlanner(Protocol):
    """A planner called once per control period ``dt`` with the current state."""

    dofs: int
    dt: float

    def reset(self) -> None:
        """Forget any plan in progress (e.g. at the start of a trial)."""
        ...

    def step(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        qdd: np.ndarray,
        target_q: np.ndarray,
        target_qd: np.ndarray | None = None,
    ) -> PlanStep:
        """The state ``dt`` later on a plan from ``(q, qd, qdd)`` to the target."""
        ...


# --- boundary validation helpers -------------------------------------------------------


def joint_vector(name: str, value, n: int | None = None) -> np.ndarray:
    """``value`` as a finite float ``(n,)`` array; scalars broadcast when ``n`` is given."""
    a = np.asarray(value, dtype=float)
    if a.ndim == 0 and n is not None:
        a = np.full(n, float(a))
    if a.ndim != 1 or a.size == 0:
        raise ValueError(f"{name} must be a non-empty vector of joint values, got {value!r}")
    if n is not None and a.shape != (n,):
        raise ValueError(f"{name} must have {n} joint values, got {a.size}: {value!r}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return a


def positive_vector(name: str, value, n: int) -> np.ndarray:
    """A finite, strictly positive ``(n,)`` limit vector (scalars broadcast)."""
    a = joint_vector(name, value, n)
    if np.any(a <= 0):
        raise ValueError(f"{name} must be > 0 for every joint, got {value!r}")
    return a


def positive_scalar(name: str, value) -> float:
    try:
        f = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not np.isfinite(f) or f <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return f


def boundary_rates(n: int, **rates) -> dict[str, np.ndarray]:
    """Validate optional boundary velocities/accelerations; ``None`` -> zeros ``(n,)``."""
    return {k: np.zeros(n) if v is None else joint_vector(k, v, n) for k, v in rates.items()}


def require_rest(planner: str, **rates) -> None:
    """Raise if any boundary rate is non-zero for a rest-to-rest planner."""
    for k, v in rates.items():
        if v is not None and np.any(np.asarray(v, dtype=float) != 0):
            raise ValueError(
                f"the {planner} planner plans from rest to rest; {k} must be 0, got {v!r}")


def clamp_times(t, duration: float) -> np.ndarray:
    """``t`` as a float array clipped to ``[0, duration]``."""
    t = np.asarray(t, dtype=float)
    if not np.all(np.isfinite(t)):
        raise ValueError("sample times must be finite")
    return np.clip(t, 0.0, duration)
