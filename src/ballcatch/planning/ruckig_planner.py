"""Time-optimal, jerk-limited planning with Ruckig (SPEC §8, extension).

* :class:`RuckigPlanner`: offline, one trajectory from a full start state to a
  full target state under velocity, acceleration and jerk limits (optionally
  stretched to a minimum duration).
* :class:`RuckigReplanner`: online, called every control period ``dt`` with the
  current joint state and a (possibly moving) target; returns the state ``dt``
  later. Ruckig recalculates whenever its input differs from the state it
  produced on the previous call (a new target, or a measured state that
  drifted), so a moving target is replanned every frame.

Ruckig needs finite limits for all three rates: missing ones are a
``ValueError`` at construction (the thesis-faithful arm has no acceleration or
jerk limits; ``CYTON_3DOF_REALISTIC`` sets them). The community edition of
Ruckig does not enforce position limits: the replanner clips the target into
``[q_min, q_max]`` instead (a moving target's overshoot is not prevented).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from math import isfinite
from typing import ClassVar

import numpy as np
import ruckig
from numpy.typing import ArrayLike

from ballcatch.planning.base import (
    PlanStatus,
    PlanStep,
    boundary_rates,
    clamp_times,
    joint_vector,
    positive_scalar,
    positive_vector,
)
from ballcatch.planning.limits import JointLimits
from ballcatch.robot.arm import ArmModel

SYNCHRONIZATION = {
    "time": ruckig.Synchronization.Time,
    "phase": ruckig.Synchronization.Phase,
    "none": ruckig.Synchronization.No,
}

#: Longest intercept time searched by ``predict_target`` (s), and its resolution (s).
MAX_INTERCEPT_TIME = 60.0
INTERCEPT_TOL = 1e-6

_RESULT_STATUS = {
    ruckig.Result.Working: PlanStatus.WORKING,
    ruckig.Result.Finished: PlanStatus.FINISHED,
    ruckig.Result.ErrorInvalidInput: PlanStatus.INVALID_INPUT,
}


def _limits(vmax, amax, jmax, n: int, who: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Validated ``(vmax, amax, jmax)``, each ``(n,)``; a ``ValueError`` names any missing."""
    missing = [k for k, v in (("vmax", vmax), ("amax", amax), ("jmax", jmax)) if v is None]
    if missing:
        raise ValueError(f"{who} needs finite velocity, acceleration and jerk limits; "
                         f"missing {', '.join(missing)}")
    return (positive_vector("vmax", vmax, n), positive_vector("amax", amax, n),
            positive_vector("jmax", jmax, n))


def _tolist(x) -> list:
    return x.tolist() if isinstance(x, np.ndarray) else [float(v) for v in np.ravel(x)]


def _sync(name: str) -> ruckig.Synchronization:
    if name not in SYNCHRONIZATION:
        raise ValueError(f"synchronization must be one of {tuple(SYNCHRONIZATION)}, got {name!r}")
    return SYNCHRONIZATION[name]


@dataclass(frozen=True, eq=False)
class RuckigTrajectory:
    """A Ruckig trajectory of ``n_joints`` joints (wraps ``ruckig.Trajectory``)."""

    trajectory: ruckig.Trajectory
    n_joints: int

    @property
    def duration(self) -> float:
        return float(self.trajectory.duration)

    def sample(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(pos, vel, acc)`` at times ``t`` ``(...,)`` s, each ``(..., n)``; t clamped."""
        t = clamp_times(t, self.duration)
        flat = t.reshape(-1)
        out = np.empty((3, flat.size, self.n_joints))
        at = self.trajectory.at_time
        for k, tk in enumerate(flat.tolist()):
            p, v, a = at(tk)
            out[0, k], out[1, k], out[2, k] = p, v, a
        shape = t.shape + (self.n_joints,)
        return out[0].reshape(shape), out[1].reshape(shape), out[2].reshape(shape)

    def peaks(self, n_samples: int = 4001) -> tuple[np.ndarray, np.ndarray]:
        """Max |velocity| and |acceleration| ``(n,)``, sampled at ``n_samples`` times."""
        _, v, a = self.sample(np.linspace(0.0, self.duration, n_samples))
        return np.abs(v).max(axis=0), np.abs(a).max(axis=0)


@dataclass(frozen=True)
class RuckigPlanner:
    """Offline Ruckig: time-optimal under ``vmax``/``amax``/``jmax`` (scalars or ``(n,)``).

    ``duration``, if given, is a minimum duration (Ruckig's ``minimum_duration``):
    the motion is slowed down to last at least that long. ``synchronization``:
    ``"time"`` (all joints arrive together), ``"phase"`` (straight line where
    possible) or ``"none"``.
    """

    vmax: ArrayLike | None = None
    amax: ArrayLike | None = None
    jmax: ArrayLike | None = None
    duration: float | None = None
    synchronization: str = "time"

    name: ClassVar[str] = "ruckig"
    accepts_boundary_rates: ClassVar[bool] = True

    def __post_init__(self) -> None:
        if any(getattr(self, k) is None for k in ("vmax", "amax", "jmax")):
            _limits(self.vmax, self.amax, self.jmax, 1, "ruckig planner")  # raises, naming them
        for name in ("vmax", "amax", "jmax"):  # sizes are checked per plan (n joints)
            value = getattr(self, name)
            positive_vector(name, value, np.asarray(value, dtype=float).size)
        _sync(self.synchronization)
        if self.duration is not None:
            object.__setattr__(self, "duration", positive_scalar("duration", self.duration))

    def plan(self, q0, qf, *, v0=None, vf=None, a0=None, af=None) -> RuckigTrajectory:
        q0 = joint_vector("q0", q0)
        n = q0.size
        qf = joint_vector("qf", qf, n)
        r = boundary_rates(n, v0=v0, vf=vf, a0=a0, af=af)
        vmax, amax, jmax = _limits(self.vmax, self.amax, self.jmax, n, "ruckig planner")
        for name, rate, bound in (("vf", r["vf"], vmax), ("af", r["af"], amax)):
            if np.any(np.abs(rate) > bound):
                raise ValueError(
                    f"ruckig planner: target {name} = {rate} exceeds its limit {bound}")
        inp = ruckig.InputParameter(n)
        inp.current_position, inp.target_position = q0.tolist(), qf.tolist()
        inp.current_velocity, inp.target_velocity = r["v0"].tolist(), r["vf"].tolist()
        inp.current_acceleration, inp.target_acceleration = r["a0"].tolist(), r["af"].tolist()
        inp.max_velocity, inp.max_acceleration = vmax.tolist(), amax.tolist()
        inp.max_jerk = jmax.tolist()
        inp.synchronization = _sync(self.synchronization)
        if self.duration is not None:
            inp.minimum_duration = self.duration
        traj = ruckig.Trajectory(n)
        try:
            result = ruckig.Ruckig(n).calculate(inp, traj)
        except ruckig.RuckigError as exc:
            raise ValueError(f"ruckig planner: {str(exc).strip()}") from None
        if result not in (ruckig.Result.Working, ruckig.Result.Finished):
            raise ValueError(f"ruckig planner: calculation failed ({result.name})")
        return RuckigTrajectory(traj, n)


@dataclass(eq=False)
class _Slot:
    """One Ruckig instance with its input/output (one arm of a batch)."""

    otg: ruckig.Ruckig
    inp: ruckig.InputParameter
    out: ruckig.OutputParameter
    elapsed: float = 0.0  # time since the last successful calculation, on out.trajectory
    has_plan: bool = False
    error: str = ""


@dataclass(eq=False)
class RuckigReplanner:
    """Online jerk-limited replanning, one step per control period ``dt`` s.

    ``vmax``, ``amax``, ``jmax``: ``(dofs,)`` (or scalars) rad/s, rad/s², rad/s³, all
    required. ``q_min``/``q_max`` ``(dofs,)`` rad (optional): the target is clipped
    into them. ``step`` takes one arm ``(dofs,)`` or a batch ``(N, dofs)`` (one
    Ruckig instance per row, created on first use).

    ``predict_target``: Ruckig plans to the target *state* as given, so a target
    moving at ``target_qd`` is reached late and tracked with a lag that decays
    only slowly (about 1/t). With ``predict_target=True`` the planner aims at
    the intercept instead: the target position is advanced by ``target_qd·τ``
    where τ solves τ = duration(plan to target_q + target_qd·τ) (bisection,
    about 20 extra Ruckig calculations per arm and frame); the arm then meets a
    target that keeps its velocity. Without an intercept within
    :data:`MAX_INTERCEPT_TIME` the target is used as given.
    """

    dofs: int = 3
    dt: float = 1.0 / 30.0
    vmax: ArrayLike | None = None
    amax: ArrayLike | None = None
    jmax: ArrayLike | None = None
    q_min: ArrayLike | None = None
    q_max: ArrayLike | None = None
    synchronization: str = "time"
    predict_target: bool = False
    limits: JointLimits = field(init=False)
    _slots: list = field(init=False, default_factory=list, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.dofs, int) or self.dofs < 1:
            raise ValueError(f"dofs must be a positive integer, got {self.dofs!r}")
        self.dt = positive_scalar("dt", self.dt)
        vmax, amax, jmax = _limits(self.vmax, self.amax, self.jmax, self.dofs, "RuckigReplanner")
        q_min = None if self.q_min is None else joint_vector("q_min", self.q_min, self.dofs)
        q_max = None if self.q_max is None else joint_vector("q_max", self.q_max, self.dofs)
        self.limits = JointLimits(vmax=vmax, amax=amax, jmax=jmax, q_min=q_min, q_max=q_max)
        self._sync = _sync(self.synchronization)
        self._vmax, self._amax, self._jmax = vmax.tolist(), amax.tolist(), jmax.tolist()
        self._zeros = [0.0] * self.dofs
        self._qlim = None if q_min is None or q_max is None else (q_min.tolist(), q_max.tolist())
        self._scratch: tuple | None = None

    @classmethod
    def from_arm(cls, arm: ArmModel, dt: float, *, position_limits: bool = True,
                 synchronization: str = "time") -> RuckigReplanner:
        """A replanner with the arm's limits; ``ValueError`` if it has no accel/jerk limits."""
        lim = JointLimits.from_arm(arm, position_limits=position_limits)
        lim.require("amax", "jmax", who="RuckigReplanner")
        return cls(dofs=3, dt=dt, vmax=lim.vmax, amax=lim.amax, jmax=lim.jmax,
                   q_min=lim.q_min, q_max=lim.q_max, synchronization=synchronization)

    # -- state ---------------------------------------------------------------------------

    def reset(self) -> None:
        """Forget every plan (start of a trial)."""
        self._slots.clear()

    def _slot(self, i: int) -> _Slot:
        while len(self._slots) <= i:
            inp = ruckig.InputParameter(self.dofs)
            inp.max_velocity, inp.max_acceleration = self._vmax, self._amax
            inp.max_jerk = self._jmax
            inp.target_acceleration = self._zeros
            inp.synchronization = self._sync
            self._slots.append(_Slot(ruckig.Ruckig(self.dofs, self.dt), inp,
                                     ruckig.OutputParameter(self.dofs)))
        return self._slots[i]

    def remaining_time(self, n: int | None = None) -> np.ndarray:
        """Time ``(N,)`` s left on each arm's current plan (0 without a plan); ``n`` rows."""
        slots = self._slots if n is None else [self._slot(i) for i in range(n)]
        return np.array([max(s.out.trajectory.duration - s.elapsed, 0.0) if s.has_plan else 0.0
                         for s in slots])

    @property
    def errors(self) -> list[str]:
        """The last error message of each arm ('' if its last step succeeded)."""
        return [s.error for s in self._slots]

    # -- the control-loop call -------------------------------------------------------------

    def step(self, q, qd, qdd, target_q, target_qd=None) -> PlanStep:
        """Next state ``dt`` s ahead on a jerk-limited plan from ``(q, qd, qdd)`` to the target.

        ``q``, ``qd``, ``qdd``, ``target_q``, ``target_qd``: ``(dofs,)`` or
        ``(N, dofs)`` rad, rad/s, rad/s²; ``target_qd`` ``None`` means arrive at rest.
        Never raises for bad values inside the loop: a non-finite input or a target
        velocity over ``vmax`` gives ``INVALID_INPUT``, a solver failure
        ``CALCULATION_ERROR``; in both cases the previous plan is continued (or,
        without one, the arm holds ``q`` at rest).
        """
        q = np.asarray(q, dtype=float)
        if q.ndim == 1:  # one arm: plain lists, NumPy call overhead would dominate
            p, v, a, status = self._step_row(
                self._slot(0), q.tolist(), _tolist(qd), _tolist(qdd), _tolist(target_q),
                None if target_qd is None else _tolist(target_qd))
            return PlanStep(np.array(p), np.array(v), np.array(a), status)
        rows = q.reshape(-1, self.dofs)
        qd, qdd, tq = (np.asarray(x, dtype=float).reshape(rows.shape) for x in (qd, qdd, target_q))
        tqd = None if target_qd is None else np.asarray(target_qd, dtype=float).reshape(rows.shape)
        out = np.empty((3,) + rows.shape)
        status = np.empty(rows.shape[0], dtype=np.int8)
        for i in range(rows.shape[0]):
            p, v, a, st = self._step_row(self._slot(i), rows[i].tolist(), qd[i].tolist(),
                                         qdd[i].tolist(), tq[i].tolist(),
                                         None if tqd is None else tqd[i].tolist())
            out[0, i], out[1, i], out[2, i], status[i] = p, v, a, st
        return PlanStep(out[0], out[1], out[2], status)

    def _intercept_time(self, q, qd, qdd, tq, tqd) -> float:
        """Smallest τ with τ = duration(plan to tq + tqd·τ), by bisection; 0 if none."""
        if self._scratch is None:
            inp = ruckig.InputParameter(self.dofs)
            inp.max_velocity, inp.max_acceleration = self._vmax, self._amax
            inp.max_jerk = self._jmax
            inp.target_acceleration = self._zeros
            inp.synchronization = self._sync
            self._scratch = (ruckig.Ruckig(self.dofs), inp, ruckig.Trajectory(self.dofs))
        otg, inp, traj = self._scratch
        inp.current_position, inp.current_velocity = q.tolist(), qd.tolist()
        inp.current_acceleration, inp.target_velocity = qdd.tolist(), tqd.tolist()

        def gap(tau: float) -> float:  # duration(tau) - tau: >= 0 until the intercept
            inp.target_position = (tq + tqd * tau).tolist()
            try:
                otg.calculate(inp, traj)
            except ruckig.RuckigError:
                return np.nan
            return traj.duration - tau

        lo, g = 0.0, gap(0.0)
        if not np.isfinite(g) or g <= 0:
            return 0.0
        hi = max(g, self.dt)
        while True:
            g_hi = gap(hi)
            if not np.isfinite(g_hi):
                return 0.0
            if g_hi <= 0:
                break
            lo, hi = hi, 2 * hi
            if hi > MAX_INTERCEPT_TIME:
                return 0.0
        while hi - lo > INTERCEPT_TOL:
            mid = 0.5 * (lo + hi)
            g_mid = gap(mid)
            if not np.isfinite(g_mid):
                return 0.0
            lo, hi = (mid, hi) if g_mid > 0 else (lo, mid)
        return hi

    def _step_row(self, s: _Slot, q: list, qd: list, qdd: list, tq: list, tqd: list | None):
        """One arm; every argument a list of ``dofs`` floats (``tqd`` None: at rest)."""
        n = self.dofs
        if tqd is None:
            tqd = self._zeros
        if not (len(q) == len(qd) == len(qdd) == len(tq) == len(tqd) == n):
            raise ValueError(f"RuckigReplanner.step: every vector needs {n} joint values")
        # checked before clipping, which would turn an infinite target into a finite one
        if not all(map(isfinite, q + qd + qdd + tq + tqd)):
            return self._fallback(s, q, PlanStatus.INVALID_INPUT, "non-finite state or target")
        if any(abs(v) > m for v, m in zip(tqd, self._vmax, strict=True)):
            return self._fallback(s, q, PlanStatus.INVALID_INPUT,
                                  f"target velocity {tqd} exceeds vmax {self._vmax}")
        if self.predict_target and any(tqd):
            tau = self._intercept_time(np.array(q), np.array(qd), np.array(qdd),
                                       np.array(tq), np.array(tqd))
            tq = [t + v * tau for t, v in zip(tq, tqd, strict=True)]
        if self._qlim is not None:
            tq = [min(max(t, lo), hi) for t, lo, hi in zip(tq, *self._qlim, strict=True)]
        inp, out = s.inp, s.out
        inp.current_position, inp.current_velocity, inp.current_acceleration = q, qd, qdd
        inp.target_position, inp.target_velocity = tq, tqd
        try:
            result = s.otg.update(inp, out)
        except ruckig.RuckigError as exc:
            # Ruckig's time synchronisation occasionally fails numerically ("error in
            # step 2 ... for t sync"); without synchronisation every joint is still
            # time-optimal and within its limits, so retry that before falling back.
            inp.synchronization = ruckig.Synchronization.No
            try:
                result = s.otg.update(inp, out)
            except ruckig.RuckigError:
                return self._fallback(s, q, PlanStatus.CALCULATION_ERROR, str(exc).strip())
            finally:
                inp.synchronization = self._sync
        status = _RESULT_STATUS.get(result, PlanStatus.CALCULATION_ERROR)
        if not status.ok:
            return self._fallback(s, q, status, f"ruckig returned {result.name}")
        s.elapsed, s.has_plan, s.error = out.time, True, ""
        return out.new_position, out.new_velocity, out.new_acceleration, status

    def _fallback(self, s: _Slot, q, status: PlanStatus, message: str):
        s.error = message
        if s.has_plan:
            s.elapsed += self.dt
            p, v, a = s.out.trajectory.at_time(s.elapsed)
            if all(map(isfinite, list(p) + list(v) + list(a))):
                return p, v, a, status
        return q, self._zeros, self._zeros, status
