"""Play offline plans in a control loop: the :class:`OnlinePlanner` face of any :class:`Planner`.

:class:`PlanFollower` keeps one plan and returns its state one control period
later at every ``step``. When the target changes it replans:

* planners that accept boundary rates (quintic, ruckig) replan at once from the
  state passed to ``step`` (q, qd, qdd), arriving with ``target_qd``;
* rest-to-rest planners (linear, trapezoid) finish the motion in progress, then
  plan from where it ended to the latest target (the simulated arm "playing a
  trapezoidal plan", SPEC §11); ``target_qd`` is ignored.

Between replans the follower is open loop: it plays its plan and does not look
at the state passed to ``step``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ballcatch.planning.base import (
    JointTrajectory,
    Planner,
    PlanStatus,
    PlanStep,
    positive_scalar,
)


@dataclass(eq=False)
class PlanFollower:
    """An online planner over ``planner``, one step per ``dt`` s, ``dofs`` joints.

    ``replan_tol`` (rad, rad/s): a target that moved by more than this (max over
    joints) triggers a replan.
    """

    planner: Planner
    dt: float = 1.0 / 30.0
    dofs: int = 3
    replan_tol: float = 1e-9
    _plan: JointTrajectory | None = field(init=False, default=None, repr=False)
    _plan_target: np.ndarray | None = field(init=False, default=None, repr=False)
    _elapsed: float = field(init=False, default=0.0, repr=False)
    error: str = field(init=False, default="")

    def __post_init__(self) -> None:
        self.dt = positive_scalar("dt", self.dt)

    def reset(self) -> None:
        self._plan, self._plan_target, self._elapsed, self.error = None, None, 0.0, ""

    @property
    def trajectory(self) -> JointTrajectory | None:
        """The plan being played (``None`` before the first step)."""
        return self._plan

    def remaining_time(self) -> float:
        """Time (s) left on the plan being played."""
        return 0.0 if self._plan is None else max(self._plan.duration - self._elapsed, 0.0)

    def step(self, q, qd, qdd, target_q, target_qd=None) -> PlanStep:
        """The plan's state ``dt`` s later; arrays ``(dofs,)`` rad, rad/s, rad/s²."""
        q, qd, qdd, tq = (np.asarray(a, dtype=float).reshape(self.dofs)
                          for a in (q, qd, qdd, target_q))
        rates = self.planner.accepts_boundary_rates
        tqd = np.zeros(self.dofs) if target_qd is None or not rates else \
            np.asarray(target_qd, dtype=float).reshape(self.dofs)
        goal = np.concatenate([tq, tqd])
        if not (np.isfinite(goal).all() and np.isfinite(q).all()
                and np.isfinite(qd).all() and np.isfinite(qdd).all()):
            self.error = "non-finite state or target"
            return self._advance(q, PlanStatus.INVALID_INPUT)
        done = self._plan is None or self._elapsed >= self._plan.duration
        changed = self._plan_target is None or \
            float(np.max(np.abs(goal - self._plan_target))) > self.replan_tol
        if changed and (rates or done):
            if self._plan is not None and not rates:
                q = self._plan.sample(np.array(self._plan.duration))[0]  # where the last plan ended
            try:
                if rates:
                    plan = self.planner.plan(q, tq, v0=qd, a0=qdd, vf=tqd)
                else:
                    plan = self.planner.plan(q, tq)
            except ValueError as exc:
                self.error = str(exc)
                return self._advance(q, PlanStatus.CALCULATION_ERROR)
            self._plan, self._plan_target, self._elapsed, self.error = plan, goal, 0.0, ""
        status = self._advance(q, PlanStatus.WORKING)
        assert self._plan is not None and self._plan_target is not None
        finished = (self._elapsed >= self._plan.duration
                    and float(np.max(np.abs(goal - self._plan_target))) <= self.replan_tol)
        return status._replace(status=PlanStatus.FINISHED) if finished else status

    def _advance(self, q, status: PlanStatus) -> PlanStep:
        if self._plan is None:
            return PlanStep(q.copy(), np.zeros(self.dofs), np.zeros(self.dofs), status)
        self._elapsed += self.dt
        p, v, a = self._plan.sample(np.array(self._elapsed))
        return PlanStep(p, v, a, status)
