"""Time-aware interception (SPEC §7.6): catch where the arm can be before the ball.

The source's closest-point strategy ignores time: it sends the arm to the
nearest predicted point whether or not the arm can get there first. This one,
every frame, samples the predicted path where a catch is possible (the slab
window of :func:`~ballcatch.strategies.predictive.path_samples`), solves the
IK of every sample (all four solutions, within the joint limits; ``samples``
instants, then ``refine`` more around the best one) and computes
the earliest time the arm can be there: joints move independently at up to
their speed limits, so T_reach = max_i |q*_i - q_i| / q̇max_i (the
time-optimal motion under box speed limits, which the joint-space command
:func:`~ballcatch.control.velocity.joint_command` realises). A sample is
feasible when T_reach <= t_ball - t; among feasible samples it takes the one
with the largest score

    margin - sigma_weight * sigma(t_ball) / v_ref,

margin = t_ball - t - T_reach (s), sigma the predicted position's standard
deviation (m, from the estimator's covariance) and v_ref the arm's linear
speed (m/s): time to spare, less the time needed to correct the expected
prediction error later. No feasible sample: with ``fallback="best-effort"``
(default) it goes for the sample with the smallest deficit if that is under
``slack`` s (the prediction may be wrong in the arm's favour), otherwise it
holds (status UNREACHABLE). It replans every frame. Its ``wait`` timing holds until
the covariance test of :mod:`~ballcatch.strategies.timing` passes with the margin as
the time to spare (``stability="covariance"``, the default; ``"spread"``: SPEC §6's
2 cm test).
"""

from __future__ import annotations

import numpy as np

from ballcatch.estimation.base import Prediction
from ballcatch.estimation.stability import STABLE_THRESHOLD
from ballcatch.robot.arm import CYTON_DATA, ArmModel
from ballcatch.robot.ik import ik_all
from ballcatch.strategies.base import TIMINGS, ArmState, Target, joint_goal_target
from ballcatch.strategies.predictive import path_samples
from ballcatch.strategies.timing import WaitGate, check_stability

FALLBACKS = ("best-effort", "hold")


def reach_times(arm, pts: np.ndarray, q: np.ndarray, max_speed: np.ndarray):
    """The fastest IK solution within the joint limits for points ``pts`` ``(S, K, 3)`` m
    from joints ``q`` ``(S, 3)`` rad at joint speeds ``max_speed`` ``(S, 3)`` rad/s: its
    reach time ``(S, K)`` s (inf where no solution lies within the limits) and joints
    ``(S, K, 3)`` rad (all four IK solutions tried, each joint at its limit speed)."""
    s_n, k_n = pts.shape[:2]
    sols, sol_ok = ik_all(arm, pts, q1_hint=np.broadcast_to(q[:, None, 0], (s_n, k_n)))
    sol_ok &= np.all((sols >= arm.q_min) & (sols <= arm.q_max), axis=-1)
    ms = max_speed[:, None, None, :]
    t_reach = np.max(np.abs(sols - q[:, None, None, :]) / ms, axis=-1)  # (S, K, 4)
    t_reach = np.where(sol_ok, t_reach, np.inf)
    best_sol = np.argmin(t_reach, axis=-1)  # (S, K)
    t_reach = np.take_along_axis(t_reach, best_sol[..., None], axis=-1)[..., 0]
    q_sol = np.take_along_axis(sols, best_sol[..., None, None], axis=-2)[..., 0, :]
    return t_reach, q_sol


class TimeAware:
    """Time-aware interception with per-frame replanning (batched)."""

    target_kind = "joints"

    def __init__(self, timing: str = "at-once", *, samples: int = 32, refine: int = 24,
                 sigma_weight: float = 1.0,
                 v_ref: float = CYTON_DATA["max_linear_speed_m_s"], fallback: str = "best-effort",
                 slack: float = 0.2, stable_threshold: float = STABLE_THRESHOLD,
                 stable_window: int | None = None, stability: str = "covariance"):
        if timing not in TIMINGS:
            raise ValueError(f"unknown timing {timing!r}; valid: {', '.join(TIMINGS)}")
        if fallback not in FALLBACKS:
            raise ValueError(f"unknown fallback {fallback!r}; valid: {', '.join(FALLBACKS)}")
        if samples < 2 or refine < 2:
            raise ValueError(f"samples and refine must be >= 2, got {samples}, {refine}")
        for name, v in (("sigma_weight", sigma_weight), ("slack", slack)):
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be >= 0, got {v!r}")
        if not (np.isfinite(v_ref) and v_ref > 0):
            raise ValueError(f"v_ref must be > 0 m/s, got {v_ref!r}")
        self.timing, self.samples, self.sigma_weight = timing, samples, sigma_weight
        self.v_ref, self.fallback, self.slack = v_ref, fallback, slack
        self.stable_threshold, self.stable_window = stable_threshold, stable_window
        self.stability = check_stability(stability)
        self._u = np.linspace(0.0, 1.0, samples)
        self._u_fine = np.linspace(0.0, 1.0, refine)

    def reset(self, n: int, arm: ArmModel, rate: float, ee0: np.ndarray, *,
              max_speed: np.ndarray | None = None) -> None:
        self.arm = arm
        self.max_speed = np.broadcast_to(arm.max_speed if max_speed is None else max_speed,
                                         (n, 3)).astype(float)
        self._gate = WaitGate(self.stability, n, rate, v_ref=self.v_ref,
                              stable_threshold=self.stable_threshold,
                              stable_window=self.stable_window)

    def _evaluate(self, prediction, sel, q, t, tau, pts, valid):
        """Score samples ``(S, K)``: margin (s), score, IK solution ``(S, K, 3)``."""
        t_reach, q_sol = reach_times(self.arm, pts, q, self.max_speed[sel])
        t_ball = tau + prediction.t_ref[sel, None]
        margin = np.where(valid, (t_ball - t) - t_reach, -np.inf)
        score = margin - self.sigma_weight * self._sigma(prediction, sel, tau) / self.v_ref
        return margin, np.where(margin >= 0, score, -np.inf), q_sol

    def target(self, prediction: Prediction, state: ArmState, t: float) -> Target:
        arm = self.arm
        ok, sel, tau, (px, py, pz), valid = path_samples(prediction, arm, t, self._u)
        n = ok.size
        s_n = sel.size
        idx = np.arange(s_n)
        q = state.q[sel]
        pts = np.stack((px, py, pz), axis=-1)  # (S, K, 3)
        margin, score, q_sol = self._evaluate(prediction, sel, q, t, tau, pts, valid)
        # Refine around the best coarse sample: feasible windows can be a few ms wide.
        feasible = margin >= 0
        k0 = np.where(feasible.any(axis=1), np.argmax(score, axis=1), np.argmax(margin, axis=1))
        k_last = tau.shape[1] - 1
        lo = tau[idx, np.maximum(k0 - 1, 0)]
        hi = tau[idx, np.minimum(k0 + 1, k_last)]
        tau2 = lo[:, None] + (hi - lo)[:, None] * self._u_fine
        c = prediction.coef[sel][:, None]
        t2 = tau2[..., None]
        pts2 = c[..., 0] + t2 * (c[..., 1] + t2 * c[..., 2])
        dz = pts2[..., 2] - arm.L1
        inside = pts2[..., 0] ** 2 + pts2[..., 1] ** 2 + dz * dz <= arm.reach**2
        valid2 = inside & (pts2[..., 2] >= 0)
        margin2, score2, q_sol2 = self._evaluate(prediction, sel, q, t, tau2, pts2, valid2)
        tau = np.concatenate([tau, tau2], axis=1)
        pts = np.concatenate([pts, pts2], axis=1)
        margin = np.concatenate([margin, margin2], axis=1)
        score = np.concatenate([score, score2], axis=1)
        q_sol = np.concatenate([q_sol, q_sol2], axis=1)
        any_feasible = (margin >= 0).any(axis=1)
        k_best = np.argmax(score, axis=1)
        k_try = np.argmax(margin, axis=1)  # smallest deficit when nothing is feasible
        deficit_ok = margin[idx, k_try] >= -self.slack
        if self.fallback == "best-effort":
            chosen = np.where(any_feasible, k_best, k_try)
            go_sel = any_feasible | deficit_ok
        else:
            chosen, go_sel = k_best, any_feasible
        point = np.zeros((n, 3))
        when = np.zeros(n)
        q_goal = np.array(state.q, dtype=float)
        has = np.zeros(n, dtype=bool)
        point[sel] = pts[idx, chosen]
        when[sel] = tau[idx, chosen] + prediction.t_ref[sel]
        q_goal[sel] = q_sol[idx, chosen]
        has[sel] = go_sel & np.isfinite(margin[idx, chosen])
        if self.timing == "wait":
            spare = np.zeros(n)
            spare[sel] = np.where(np.isfinite(margin[idx, chosen]), margin[idx, chosen], 0.0)
            go = has & self._gate.update(prediction, point, when, has, spare)
        else:
            go = has
        return joint_goal_target(prediction, state, point, when, q_goal, has, go)

    def _sigma(self, prediction: Prediction, sel: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Predicted position standard deviation (m) at ``tau`` ``(S, K)``; 0 without covariance."""
        if prediction.cov is None or self.sigma_weight == 0:
            return np.zeros_like(tau)
        c = prediction.cov[sel]  # (S, 3 axes, 3, 3)
        t1, t2 = tau, tau * tau
        var = np.zeros_like(tau)
        for a in range(3):
            ca = c[:, a]
            var += (ca[:, 0, 0, None] + 2 * ca[:, 0, 1, None] * t1
                    + (2 * ca[:, 0, 2, None] + ca[:, 1, 1, None]) * t2
                    + 2 * ca[:, 1, 2, None] * t1 * t2 + ca[:, 2, 2, None] * t2 * t2)
        return np.sqrt(np.clip(var, 0.0, None))
