"""Joint-space trajectory planning (SPEC §8): linear, quintic, trapezoid, Ruckig.

Offline: ``make_planner("trapezoid", duration=1.0, ta=0.3).plan(q0, qf).sample(t)``.
Online (every control frame): ``RuckigReplanner.from_arm(CYTON_3DOF_REALISTIC,
dt).step(q, qd, qdd, target_q)`` or ``online_planner(name, dt, arm)``.
See docs/planning.md.
"""

from ballcatch.planning.base import (
    JointTrajectory,
    OnlinePlanner,
    Planner,
    PlanStatus,
    PlanStep,
)
from ballcatch.planning.follower import PlanFollower
from ballcatch.planning.limits import JointLimits
from ballcatch.planning.linear import LinearPlanner, LinearTrajectory
from ballcatch.planning.quintic import QuinticPlanner, QuinticTrajectory
from ballcatch.planning.registry import (
    PLANNERS,
    REQUIRED_LIMITS,
    make_planner,
    online_planner,
    planner_from_limits,
)
from ballcatch.planning.ruckig_planner import RuckigPlanner, RuckigReplanner, RuckigTrajectory
from ballcatch.planning.trapezoid import TrapezoidPlanner, TrapezoidTrajectory

__all__ = [
    "PLANNERS", "REQUIRED_LIMITS", "JointLimits", "JointTrajectory", "LinearPlanner",
    "LinearTrajectory", "OnlinePlanner", "PlanFollower", "PlanStatus", "PlanStep", "Planner",
    "QuinticPlanner", "QuinticTrajectory", "RuckigPlanner", "RuckigReplanner",
    "RuckigTrajectory", "TrapezoidPlanner", "TrapezoidTrajectory", "make_planner",
    "online_planner", "planner_from_limits",
]
