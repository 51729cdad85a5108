"""The per-frame chain every host calls: measurement -> estimator -> strategy -> command.

    state = initial(config, n, q0, max_speed)
    state, command = on_frame(state, t, measured, valid, q, active)

Batched over N trials: measurements ``(N, 3)`` m (world), validity ``(N,)``,
joints ``(N, 3)`` rad. One trial is N = 1. The three stages are also callable
alone, for hosts that split the chain across processes (the ROS graph runs
:func:`perceive` and :func:`decide` in its estimation node and
:func:`command` in its IK node):

1. :func:`perceive` — the latency queue (whole frames, :class:`FrameClock`)
   and the estimator update;
2. :func:`decide` — the estimator's prediction and the strategy's target;
3. :func:`command` — the controller (velocity motion: the Cartesian law, or the
   joint-space law when the strategy gives a joint goal) or the planner goal
   (planner motions: the strategy's joint goal, else the IK solution of the
   target point nearest the current joints, latched until the next one).

The state holds the estimator and strategy objects (which keep their own
batched arrays); :func:`on_frame` advances it in place and returns it. Nothing
is global: two states never share anything, and the same inputs give the same
commands bit for bit.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from ballcatch.control import make_controller
from ballcatch.control.velocity import VelocityController, joint_command
from ballcatch.estimation import Estimator, Prediction, make_estimator
from ballcatch.pipeline.command import Command, CommandKind
from ballcatch.pipeline.config import PipelineConfig
from ballcatch.robot.ik import ik_select
from ballcatch.robot.kinematics import forward
from ballcatch.strategies import ArmState, Strategy, Target, make_strategy


@dataclass(eq=False)
class Commander:
    """The command stage: controller, per-trial speed limits ``(N, 3)`` rad/s, latched goal."""

    config: PipelineConfig
    controller: VelocityController
    max_speed: np.ndarray
    goal: np.ndarray  # (N, 3) rad: the planner goal in effect
    has_goal: np.ndarray  # (N,) bool

    @classmethod
    def start(cls, config: PipelineConfig, q0: np.ndarray, max_speed: np.ndarray) -> Commander:
        n = q0.shape[0]
        return cls(config, make_controller(config.controller.name, **config.controller.kwargs()),
                   np.broadcast_to(np.asarray(max_speed, float), (n, 3)).copy(),
                   np.array(q0, dtype=float), np.zeros(n, dtype=bool))


@dataclass(eq=False)
class PipelineState:
    """Where the chain of N trials stands: estimator, strategy, latency queue, commander."""

    config: PipelineConfig
    n: int
    estimator: Estimator
    strategy: Strategy
    commander: Commander
    pending: deque = field(default_factory=deque)
    frames: int = 0


def initial(config: PipelineConfig, n: int, q0: np.ndarray, max_speed: np.ndarray | None = None
            ) -> PipelineState:
    """A fresh chain for ``n`` trials starting at joints ``q0`` ``(N, 3)`` rad (or ``(3,)``).

    ``max_speed`` ``(N, 3)`` or ``(3,)`` rad/s: each trial's speed limits (default the arm's).
    """
    arm = config.arm
    q0 = np.broadcast_to(np.asarray(q0, dtype=float), (n, 3)).copy()
    ms = np.broadcast_to(np.asarray(arm.max_speed if max_speed is None else max_speed, float),
                         (n, 3)).copy()
    estimator = make_estimator(config.estimator.name, **config.estimator.kwargs())
    estimator.reset(n)
    strategy = make_strategy(config.strategy.name, config.timing, **config.strategy.kwargs())
    strategy.reset(n, arm, config.clock.rate, forward(arm, q0), max_speed=ms)
    return PipelineState(config, n, estimator, strategy, Commander.start(config, q0, ms))


def perceive(state: PipelineState, t: float | np.ndarray, measured: np.ndarray,
             valid: np.ndarray) -> None:
    """Queue this frame's measurements (taken at ``t`` s) and feed the estimator the ones
    whose latency has passed (``clock.latency_frames`` frames later).

    One sample per trial: ``measured`` ``(N, 3)`` m, ``valid`` ``(N,)``, ``t`` scalar or
    ``(N,)``. Several (a recording whose samples came faster than the frames): ``measured``
    ``(N, S, 3)``, ``valid`` ``(N, S)``, ``t`` ``(N, S)``, each trial's samples in time
    order; the estimator gets them one slot after the other. An unused slot is invalid
    with a NaN stamp, which every estimator ignores (tests/pipeline/test_sample_slots.py).
    """
    n = state.n
    p = np.asarray(measured, dtype=float)
    v = np.asarray(valid, bool)
    if p.ndim == 2:
        p, v = p[:, None], v[:, None]
    t_arr = np.broadcast_to(np.asarray(t, dtype=float).reshape(
        (n, -1) if np.ndim(t) else (1, 1)), v.shape).copy()
    state.pending.append((t_arr, p, v))
    if len(state.pending) > state.config.clock.latency_frames:
        t_m, p_m, v_m = state.pending.popleft()
        for k in range(v_m.shape[1]):
            state.estimator.update(t_m[:, k], p_m[:, k], v_m[:, k])
    state.frames += 1


def decide(state: PipelineState, t: float, q: np.ndarray, ee: np.ndarray | None = None
           ) -> tuple[Target, Prediction]:
    """The strategy's target at ``t`` s for joints ``q`` ``(N, 3)`` rad (end-effector ``ee``
    ``(N, 3)`` m, computed from ``q`` when not given), and the prediction."""
    pred = state.estimator.prediction()
    ee = forward(state.config.arm, q) if ee is None else ee
    return state.strategy.target(pred, ArmState(q=q, ee=ee), t), pred


def command(commander: Commander, target: Target, prediction: Prediction | None, q: np.ndarray,
            active: np.ndarray | None = None) -> Command:
    """The joint command for ``target`` from joints ``q`` ``(N, 3)`` rad.

    ``active`` ``(N,)``: trials still running (the others hold). Velocity motion: the
    limited joint velocity over the nominal frame period (joint-space law where the
    target carries a joint goal, else the controller's Cartesian law). Planner motion:
    the strategy's joint goal or the IK solution nearest ``q``, latched where the
    strategy moves and the point is reachable.
    """
    cfg = commander.config
    arm, n = cfg.arm, q.shape[0]
    move = target.move if active is None else target.move & active
    zeros = np.zeros((n, 3))
    if cfg.motion == "velocity":
        dt = cfg.clock.period
        if target.q_goal is None:
            qd = commander.controller.command(arm, q, target.point, move, dt, commander.max_speed)
        else:
            qd = joint_command(q, target.q_goal, move, dt, commander.max_speed)
        kind = np.where(move, CommandKind.VELOCITY, CommandKind.HOLD).astype(np.int8)
        return Command(kind, qd, commander.goal.copy(), np.zeros(n, dtype=bool), target,
                       prediction)
    if target.q_goal is None:
        q_goal, reach = ik_select(arm, target.point, q)
    else:
        q_goal, reach = target.q_goal, np.ones(n, dtype=bool)
    take = move & reach
    commander.goal = np.where(take[:, None], q_goal, commander.goal)
    commander.has_goal = commander.has_goal | take
    go = commander.has_goal if active is None else commander.has_goal & active
    kind = np.where(go, CommandKind.GOAL, CommandKind.HOLD).astype(np.int8)
    return Command(kind, zeros, commander.goal.copy(), take, target, prediction)


def on_frame(state: PipelineState, t: float, measured: np.ndarray, valid: np.ndarray,
             q: np.ndarray, active: np.ndarray | None = None, ee: np.ndarray | None = None,
             t_measured: float | np.ndarray | None = None) -> tuple[PipelineState, Command]:
    """One camera frame for every trial: measurements ``(N, 3)`` m taken at ``t`` s
    (``valid`` ``(N,)``), the arm at joints ``q`` ``(N, 3)`` rad (``ee`` its end-effector
    ``(N, 3)`` m, if the host has it: saves a forward kinematics); ``active`` ``(N,)``
    (default all): trials still running — an inactive trial's measurement is not used
    and its command is HOLD. ``t_measured`` (s, scalar or ``(N,)``): when the samples were
    taken, if not at the frame instant (a recorded sample delivered at the next frame
    keeps its own stamp); the strategy still decides at ``t``. Several samples per trial
    and frame: ``measured`` ``(N, S, 3)``, ``valid`` and ``t_measured`` ``(N, S)``
    (:func:`perceive`)."""
    valid = np.asarray(valid, bool)
    if active is not None:
        valid = valid & (active[:, None] if valid.ndim == 2 else active)
    perceive(state, t if t_measured is None else t_measured, measured, valid)
    target, pred = decide(state, t, q, ee)
    return state, command(state.commander, target, pred, q, active)
