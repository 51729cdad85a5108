"""The kinematic host: all trials of a batch advance together, frame by frame.

Per camera frame k (at physics step ``clock.frame_steps``: round(k / (rate dt)), dt = 1 ms):

1. the catch monitor records the ball-to-end-effector distance at the frame instant;
2. perception measures the ball (noise, drops; :func:`~ballcatch.perception.measure`,
   or a camera-in-the-loop override);
3. the frame pipeline (:func:`ballcatch.pipeline.on_frame`: latency, estimator,
   strategy, controller or planner goal) returns a tagged command;
4. the host executes it until the next frame: a joint velocity held constant,
   q(t_k + m dt) = clamp(q_k + q̇ m dt) (Euler with clamping, exact for a constant
   command), or the planner motion stepped at 1 ms towards the joint goal;
5. after the last frame the catch monitor (:mod:`ballcatch.sim.monitor`) evaluates
   every 1 ms step that could matter.

A trial ends when the ball centre falls below the floor (z < 0) or at ``t_max``.
Trials never interact, and every operation is elementwise per trial, so a batch
gives bit-identical records to the same trials run one at a time.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields

import numpy as np

from ballcatch.control.linalg3 import norm
from ballcatch.perception.measurement import measure
from ballcatch.pipeline import Command, CommandKind, initial, on_frame
from ballcatch.robot.kinematics import forward
from ballcatch.sim.config import CatchRule, SimConfig, TrialBatch
from ballcatch.sim.monitor import MonitorResult, catch_monitor
from ballcatch.sim.motion import PlannerMotion
from ballcatch.sim.truth import BallTruth, end_times
from ballcatch.strategies import Status

#: Per-frame log keys (``simulate_batch(log=True)``): arrays ``(K, N, ...)``.
LOG_KEYS = ("t", "measured", "valid", "q", "qdot", "ee", "ball", "target", "catch_point",
            "has_catch_point", "status", "coef", "t_ref", "pred_ok", "command", "q_goal")


@dataclass(frozen=True, eq=False)
class BatchResult:
    """Per-trial outcomes, arrays of length N (times in s, distances in m).

    ``caught`` follows ``catch_rule``; both rules' results are kept.
    ``catch_time`` is 0 where not caught (see ``caught``). ``logs`` holds
    per-frame arrays ``(K, N, ...)`` when requested, else None. The per-trial
    record of these arrays is :class:`ballcatch.sim.schema.TrialRecord`.
    """

    catch_rule: CatchRule
    caught: np.ndarray
    catch_time: np.ndarray
    min_distance: np.ndarray
    min_distance_time: np.ndarray
    caught_continuous: np.ndarray
    catch_time_continuous: np.ndarray
    caught_frame: np.ndarray
    catch_time_frame: np.ndarray
    min_distance_frame: np.ndarray
    min_distance_frame_time: np.ndarray
    action_count: np.ndarray
    frames: np.ndarray
    rejected_measurements: np.ndarray
    end_time: np.ndarray
    final_q: np.ndarray
    peak_joint_speed: np.ndarray
    peak_joint_accel: np.ndarray
    peak_joint_jerk: np.ndarray
    logs: dict | None = None

    def __len__(self) -> int:
        return self.caught.shape[0]


#: The per-trial array fields of a :class:`BatchResult`.
BatchResult.FIELDS = tuple(f.name for f in fields(BatchResult)
                           if f.name not in ("catch_rule", "logs"))


class _Arm:
    """The kinematic arm of every trial: joints, the frame history the monitor needs,
    and the peak speed / acceleration / jerk."""

    def __init__(self, config: SimConfig, batch: TrialBatch, n_frames: int):
        n, dt = len(batch), config.physics_step
        self.arm, self.dt, self.max_speed = config.arm, dt, batch.max_speed
        self.q = batch.q0.copy()
        self.ee = forward(self.arm, self.q)
        self.hist_q = np.zeros((n_frames, n, 3))
        self.hist_qd = np.zeros((n_frames, n, 3))
        self.hist_qd_bound = np.zeros((n_frames, n, 3))  # max |q̇| per joint within each interval
        self.actions = np.zeros(n, np.int64)
        self.peak_qd, self.peak_acc, self.peak_jerk = np.zeros(n), np.zeros(n), np.zeros(n)
        self.qd_prev = np.zeros((n, 3))
        self.planner = None if config.motion == "velocity" else \
            PlannerMotion(config.motion, self.arm, batch.max_speed, dt)
        self.q_paths: list[np.ndarray] = []  # planner modes: joints at every 1 ms step
        self.qd_plan, self.qdd_plan = np.zeros((n, 3)), np.zeros((n, 3))

    def execute(self, k: int, cmd: Command, active: np.ndarray, span_steps: int) -> np.ndarray:
        """Run ``cmd`` for ``span_steps`` physics steps; returns the logged joint velocity."""
        span = span_steps * self.dt
        self.hist_q[k] = self.q
        if self.planner is None:
            qd = cmd.qd
            self.hist_qd_bound[k] = np.abs(qd)
            self.actions += (cmd.kind == CommandKind.VELOCITY) & np.any(qd != 0.0, axis=1)
            jump = np.max(np.abs(qd - self.qd_prev), axis=1) * active
            self.peak_acc = np.maximum(self.peak_acc, jump / self.dt)
            self.peak_jerk = np.maximum(self.peak_jerk, jump / (self.dt * self.dt))
            self.qd_prev = np.where(active[:, None], qd, self.qd_prev)
            q_next = np.clip(self.q + qd * span, self.arm.q_min, self.arm.q_max)
        else:
            path, self.qd_plan, self.qdd_plan = self.planner.run(
                self.q, self.qd_plan, self.qdd_plan, cmd.q_goal, cmd.kind == CommandKind.GOAL,
                span_steps)
            self.q_paths.append(path[:-1])
            qd = (path[-1] - self.q) / span  # mean velocity over the interval, for logs
            self.hist_qd_bound[k] = np.max(np.abs(np.diff(path, axis=0)), axis=0) / self.dt
            self.actions += active & np.any(path[-1] != self.q, axis=1)
            q_next = path[-1]
        self.hist_qd[k] = qd
        self.peak_qd = np.maximum(self.peak_qd,
                                  np.max(self.hist_qd_bound[k] / self.max_speed, axis=1))
        self.q = np.where(active[:, None], q_next, self.q)
        self.ee = forward(self.arm, self.q)
        return qd

    def sub_steps(self, frame_step: np.ndarray, end_step: np.ndarray, k_done: int) -> Callable:
        """``q_sub(kk, ii, m)``: joints of trials ``ii`` at steps ``frame_step[kk] + m``
        (and, for planner motions, the peak acceleration and jerk over each flight)."""
        arm, dt = self.arm, self.dt
        if self.planner is None:
            hq, hqd = self.hist_q[:k_done], self.hist_qd[:k_done]

            def q_sub(kk, ii, m):
                return np.clip(hq[kk, ii, None, :] + hqd[kk, ii, None, :]
                               * (m[None, :, None] * dt), arm.q_min, arm.q_max)
            return q_sub
        n = self.q.shape[0]
        q_all = np.concatenate(self.q_paths + [self.q[None]], axis=0)  # (steps + 1, N, 3)
        # Finite differences over each trial's own flight only (the arm is frozen after it).
        q_all = np.where((np.arange(q_all.shape[0])[:, None] <= end_step)[..., None], q_all,
                         q_all[np.minimum(end_step, q_all.shape[0] - 1), np.arange(n)][None])
        self.peak_acc, self.peak_jerk = _planner_peaks(q_all, end_step, dt, self.peak_acc,
                                                       self.peak_jerk)
        fs = frame_step

        def q_sub(kk, ii, m):
            idx = np.minimum(fs[kk, None] + m[None, :], q_all.shape[0] - 1)
            return q_all[idx, ii[:, None]]
        return q_sub


def _planner_peaks(q_all, end_step, dt, peak_acc, peak_jerk):
    """Peak |q̈| and |q⃛| ``(N,)`` from the 1 ms joint path ``(S, N, 3)`` within each flight."""
    vel = np.diff(q_all, axis=0) / dt
    acc = np.diff(vel, axis=0) / dt
    inside = (np.arange(acc.shape[0])[:, None] + 2 <= end_step)[..., None]
    if len(acc):
        peak_acc = np.max(np.abs(np.where(inside, acc, 0.0)), axis=(0, 2))
    jerk = np.diff(acc, axis=0) / dt
    inside = (np.arange(jerk.shape[0])[:, None] + 3 <= end_step)[..., None]
    if len(jerk):
        peak_jerk = np.max(np.abs(np.where(inside, jerk, 0.0)), axis=(0, 2))
    return peak_acc, peak_jerk


def simulate_batch(
    config: SimConfig,
    batch: TrialBatch,
    *,
    log: bool = False,
    measurements: Callable | None = None,
) -> BatchResult:
    """Simulate every trial of ``batch`` under ``config``.

    ``log``: keep per-frame logs (memory O(frames x N); for plots and few trials).
    ``measurements``: optional override ``f(k, t, truth (N,3)) -> (p (N,3), valid (N,))``
    replacing the noise model (e.g. a camera-in-the-loop detector); it may return a third
    element, the samples' own times ``(N,)`` s, which the estimator then receives instead
    of the frame instant (recorded flights); or several samples per trial and frame:
    ``(N, S, 3)``, ``(N, S)``, ``(N, S)`` (time order; unused slots invalid with NaN times).
    """
    n, dt, clock = len(batch), config.physics_step, config.clock
    t_end = end_times(batch, config)
    end_step = np.floor(t_end / dt + 1e-9).astype(np.int64)
    last_step = int(end_step.max()) if n else 0
    n_frames = clock.n_frames(last_step * dt)
    frame_step = clock.frame_steps(n_frames + 1)
    truth = BallTruth(batch, config, int(frame_step[-1]))
    state = initial(config.pipeline, n, batch.q0, batch.max_speed)
    arm = _Arm(config, batch, n_frames)
    frames = np.zeros(n, np.int64)
    hist_d = np.full((n_frames + 1, n), np.inf)
    hist_active = np.zeros((n_frames, n), dtype=bool)
    logs = {k: [] for k in LOG_KEYS} if log else None

    k_done = n_frames
    for k in range(n_frames):
        step = frame_step[k]
        active = step <= end_step
        if not active.any():
            k_done = k
            break
        t = step * dt
        ball = truth.at_step(step)
        hist_d[k] = norm(ball - arm.ee)
        hist_active[k] = active
        frames += active
        t_meas = None
        if measurements is None:
            meas, valid = measure(ball, batch.seed, k, batch.noise,
                                  config.perception.drop_probability,
                                  config.perception.noise_kind)
        else:
            meas, valid, *stamp = measurements(k, t, ball)
            t_meas = stamp[0] if stamp else None
        q, ee = arm.q, arm.ee
        state, cmd = on_frame(state, t, meas, valid, q, active, ee, t_meas)
        qd = arm.execute(k, cmd, active, int(frame_step[k + 1] - step))
        if log:  # the newest sample of the frame when a hook delivered several
            last = np.ndim(valid) == 2
            _log(logs, n, t, np.asarray(meas)[:, -1] if last else meas,
                 np.asarray(valid)[:, -1] if last else valid, q, qd, ee, ball, cmd)
    # Distance at the frame after the last one (bounds the last interval).
    hist_d[k_done] = norm(truth.at_step(int(frame_step[k_done])) - arm.ee)
    fs = frame_step[: k_done + 1]
    q_sub = arm.sub_steps(fs, end_step, k_done)
    mon = catch_monitor(config.arm, config.capture_radius, dt, config.g, truth, fs, end_step,
                        np.asarray(norm(batch.v)), q_sub, arm.hist_qd_bound[:k_done],
                        hist_d[: k_done + 1], hist_active[:k_done])
    return _result(config, mon, arm, frames, state.estimator.n_rejected.copy(), t_end, logs)


def _log(logs: dict, n: int, t, meas, valid, q, qd, ee, ball, cmd: Command) -> None:
    tgt, pred = cmd.target, cmd.prediction
    for key, val in (("t", np.full(n, t)), ("measured", meas), ("valid", valid), ("q", q),
                     ("qdot", qd), ("ee", ee), ("ball", ball), ("target", tgt.point),
                     ("catch_point", tgt.catch_point), ("has_catch_point", tgt.has_catch_point),
                     ("status", tgt.status), ("coef", pred.coef), ("t_ref", pred.t_ref),
                     ("pred_ok", pred.ok), ("command", cmd.kind), ("q_goal", cmd.q_goal)):
        logs[key].append(np.array(val))


def _result(config: SimConfig, mon: MonitorResult, arm: _Arm, frames, rejected, t_end,
            logs) -> BatchResult:
    cont = config.catch_rule == CatchRule.CONTINUOUS
    return BatchResult(
        catch_rule=config.catch_rule,
        caught=(mon.caught_continuous if cont else mon.caught_frame).copy(),
        catch_time=(mon.catch_time_continuous if cont else mon.catch_time_frame).copy(),
        min_distance=mon.min_distance if cont else mon.min_distance_frame,
        min_distance_time=mon.min_distance_time if cont else mon.min_distance_frame_time,
        caught_continuous=mon.caught_continuous, catch_time_continuous=mon.catch_time_continuous,
        caught_frame=mon.caught_frame, catch_time_frame=mon.catch_time_frame,
        min_distance_frame=mon.min_distance_frame,
        min_distance_frame_time=mon.min_distance_frame_time,
        action_count=arm.actions, frames=frames, rejected_measurements=rejected,
        end_time=t_end, final_q=arm.q, peak_joint_speed=arm.peak_qd,
        peak_joint_accel=arm.peak_acc, peak_joint_jerk=arm.peak_jerk,
        logs=None if logs is None else {k: np.stack(v) for k, v in logs.items()},
    )


__all__ = ["LOG_KEYS", "BatchResult", "Status", "end_times", "simulate_batch"]
