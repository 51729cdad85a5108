"""The planner registries: names -> classes, and factories from limits or an arm."""

from __future__ import annotations

from ballcatch.planning.base import OnlinePlanner, Planner
from ballcatch.planning.follower import PlanFollower
from ballcatch.planning.limits import JointLimits
from ballcatch.planning.linear import LinearPlanner
from ballcatch.planning.quintic import QuinticPlanner
from ballcatch.planning.ruckig_planner import RuckigPlanner, RuckigReplanner
from ballcatch.planning.trapezoid import TrapezoidPlanner
from ballcatch.robot.arm import ArmModel

#: Offline point-to-point planners by name (each a frozen dataclass of parameters).
PLANNERS: dict[str, type] = {
    "linear": LinearPlanner,
    "quintic": QuinticPlanner,
    "trapezoid": TrapezoidPlanner,
    "ruckig": RuckigPlanner,
}

#: The limits each planner needs when it plans in the least time.
REQUIRED_LIMITS: dict[str, tuple[str, ...]] = {
    "linear": ("vmax",),
    "quintic": ("vmax",),
    "trapezoid": ("vmax", "amax"),
    "ruckig": ("vmax", "amax", "jmax"),
}


def make_planner(name: str, **params) -> Planner:
    """``PLANNERS[name](**params)``; a ``ValueError`` lists the valid names."""
    if name not in PLANNERS:
        raise ValueError(f"unknown planner {name!r}; valid: {', '.join(PLANNERS)}")
    return PLANNERS[name](**params)


def _as_limits(limits: JointLimits | ArmModel) -> JointLimits:
    return JointLimits.from_arm(limits) if isinstance(limits, ArmModel) else limits


def planner_from_limits(name: str, limits: JointLimits | ArmModel) -> Planner:
    """The least-time planner ``name`` under ``limits`` (or an arm's limits).

    Uses vmax (linear), vmax and amax if set (quintic), vmax and amax
    (trapezoid), vmax, amax and jmax (ruckig); missing ones are a ``ValueError``.
    """
    if name not in PLANNERS:
        raise ValueError(f"unknown planner {name!r}; valid: {', '.join(PLANNERS)}")
    lim = _as_limits(limits)
    lim.require(*REQUIRED_LIMITS[name], who=f"the {name} planner")
    if name == "linear":
        return LinearPlanner(vmax=lim.vmax)
    if name == "quintic":
        return QuinticPlanner(vmax=lim.vmax, amax=lim.amax)
    if name == "trapezoid":
        return TrapezoidPlanner(vmax=lim.vmax, amax=lim.amax)
    return RuckigPlanner(vmax=lim.vmax, amax=lim.amax, jmax=lim.jmax)


def online_planner(name: str, dt: float, limits: JointLimits | ArmModel) -> OnlinePlanner:
    """An online planner for a control loop of period ``dt`` s.

    ``"ruckig"`` -> :class:`RuckigReplanner` (replans every frame from the current
    state); any other name in :data:`PLANNERS` -> :class:`PlanFollower` over
    :func:`planner_from_limits`.
    """
    lim = _as_limits(limits)
    if name == "ruckig":
        lim.require("vmax", "amax", "jmax", who="RuckigReplanner")
        return RuckigReplanner(dofs=lim.n_joints, dt=dt, vmax=lim.vmax, amax=lim.amax,
                               jmax=lim.jmax, q_min=lim.q_min, q_max=lim.q_max)
    return PlanFollower(planner_from_limits(name, lim), dt=dt, dofs=lim.n_joints)
