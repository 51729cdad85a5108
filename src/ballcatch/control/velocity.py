"""Differential-kinematics velocity control (SPEC §3.3), batched.

A target point p* (m, world) becomes an end-effector velocity
v_e = (p* - x_e)/dt (dt the control period), then joint velocities through one
of the inverse maps below, then the speed limits scale the whole vector
(direction preserved), then Euler integration with joint clamping.
Joint vectors ``(N, 3)`` rad (rad/s), positions ``(N, 3)`` m, world frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ballcatch.control.linalg3 import jjt, matvec, norm, solve_sym, tmatvec
from ballcatch.robot.arm import ArmModel
from ballcatch.robot.kinematics import det_jacobian, forward, inverse_jacobian, jacobian

#: Inverse maps from end-effector to joint velocity.
METHODS = ("jinv", "dls", "jt")


@dataclass(frozen=True)
class VelocityController:
    """Maps a target point to a limited joint-velocity command.

    ``method``: ``jinv`` — closed-form J^-1 (the source's), switching to damped
    least squares where the manipulability w = |det J| falls below
    ``w_threshold`` (m^3) with Nakamura's variable damping
    k² = damping² (1 - w/w_threshold)²; ``dls`` — damped least squares
    J^T (J J^T + damping² I)^-1 everywhere; ``jt`` — Jacobian transpose
    q̇ = J^T K e with K = ``jt_gain``/dt (1/(m s)).
    ``gain`` scales the closed-loop error term (CLIK q̇ = J^-1 (ẋ_d + K e) with
    K = gain/dt and ẋ_d = 0 for a still target).
    """

    method: str = "jinv"
    gain: float = 1.0
    w_threshold: float = 2e-3
    damping: float = 0.05
    jt_gain: float = 4.0

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"unknown control method {self.method!r}; valid: {', '.join(METHODS)}")
        for name in ("gain", "w_threshold", "damping", "jt_gain"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"VelocityController.{name} must be > 0, got {v!r}")

    def joint_velocity(self, arm: ArmModel, q: np.ndarray, ee_velocity: np.ndarray) -> np.ndarray:
        """Unlimited joint velocity ``(N, 3)`` rad/s realising ``ee_velocity`` ``(N, 3)`` m/s."""
        j = jacobian(arm, q)
        if self.method == "jt":
            return tmatvec(j, ee_velocity) * self.jt_gain
        if self.method == "dls":
            k2 = np.full(q.shape[:-1], self.damping**2)
        else:
            w = np.abs(det_jacobian(arm, q))
            near = w < self.w_threshold
            k2 = np.where(near, (self.damping * (1.0 - w / self.w_threshold)) ** 2, 0.0)
        if self.method == "dls":
            return _damped(j, k2, ee_velocity)
        with np.errstate(invalid="ignore", over="ignore"):
            qd = matvec(inverse_jacobian(arm, q), ee_velocity)
        damped = k2 > 0  # only the near-singular rows need the damped solve
        if damped.any():
            qd[damped] = _damped(j[damped], k2[damped], ee_velocity[damped])
        return qd

    def command(self, arm: ArmModel, q: np.ndarray, target: np.ndarray, move: np.ndarray,
                dt: float, max_speed: np.ndarray) -> np.ndarray:
        """Limited joint velocity ``(N, 3)`` towards ``target`` ``(N, 3)``; zero where not ``move``.

        ``max_speed`` ``(N, 3)`` or ``(3,)`` rad/s; ``dt`` the control period (s).
        """
        ee = forward(arm, q)
        ve = (np.where(move[..., None], target, ee) - ee) * (self.gain / dt)
        qd = self.joint_velocity(arm, q, ve)
        qd = np.where(np.isfinite(qd), qd, 0.0)
        qd = limit_speed(qd, max_speed)
        return np.where(move[..., None], qd, 0.0)


def _damped(j: np.ndarray, k2: np.ndarray, ee_velocity: np.ndarray) -> np.ndarray:
    """Damped least squares J^T (J J^T + k² I)^-1 v for rows ``(..., 3, 3)``, ``k2`` ``(...)``."""
    a = jjt(j) + k2[..., None, None] * np.eye(3)
    return tmatvec(j, solve_sym(a, ee_velocity))


def joint_command(q: np.ndarray, q_goal: np.ndarray, move: np.ndarray, dt: float,
                  max_speed: np.ndarray) -> np.ndarray:
    """Joint-space velocity ``(N, 3)`` towards ``q_goal``: each joint at up to its own limit.

    q̇_i = clip((q*_i - q_i)/dt, ±max_i): every joint arrives as early as its
    speed allows (the time-optimal motion under box speed limits); zero where
    not ``move``.
    """
    ms = np.asarray(max_speed)
    qd = np.clip((q_goal - q) / dt, -ms, ms)
    return np.where(move[..., None], qd, 0.0)


def limit_speed(qdot: np.ndarray, max_speed: np.ndarray) -> np.ndarray:
    """Scale each joint-velocity vector ``(N, 3)`` by k = min(1, min_i max_i/|q̇_i|).

    The direction is preserved; afterwards |q̇_i| <= max_speed_i for every joint.
    """
    ratio = np.abs(qdot) / np.asarray(max_speed)
    worst = np.maximum(np.maximum(ratio[..., 0], ratio[..., 1]), ratio[..., 2])
    k = np.where(worst > 1.0, 1.0 / np.where(worst > 1.0, worst, 1.0), 1.0)
    out = qdot * k[..., None]
    # Guard the last ulp: the scaled vector must never exceed the limit.
    return np.clip(out, -np.asarray(max_speed), np.asarray(max_speed))


def integrate(arm: ArmModel, q: np.ndarray, qdot: np.ndarray, dt: float | np.ndarray) -> np.ndarray:
    """Euler step q + q̇ dt, clamped to the joint limits. ``dt`` scalar or broadcastable (s)."""
    dt = np.asarray(dt, dtype=float)
    return np.clip(q + qdot * (dt[..., None] if dt.ndim else dt), arm.q_min, arm.q_max)


def ee_speed_bound(arm: ArmModel, qdot: np.ndarray) -> np.ndarray:
    """An upper bound (m/s) on the end-effector speed under joint velocity ``qdot`` ``(N, 3)``.

    |ẋ| <= |q̇1| (L2+L3) + |q̇2| (L2+L3) + |q̇3| L3 (each joint's lever arm).
    """
    a = np.abs(qdot)
    return (a[..., 0] + a[..., 1]) * arm.reach + a[..., 2] * arm.L3


__all__ = ["METHODS", "VelocityController", "ee_speed_bound", "integrate", "joint_command",
           "limit_speed", "norm"]
