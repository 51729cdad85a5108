"""Inverse kinematics of the 3-DOF arm (SPEC §3.2) and reachability.

Positions ``p`` are ``(..., 3)`` in the world frame (m); joint vectors ``(..., 3)`` rad.
Unreachable points give *no* solution: a ``False`` in the validity mask, never NaN.
"""

from __future__ import annotations

import numpy as np

from ballcatch.robot.arm import ArmModel
from ballcatch.robot.kinematics import forward, jacobian

#: Points closer than this to the z axis (m) are treated as on the shoulder
#: singularity: q1 is then free and taken from the current configuration.
SHOULDER_AXIS_TOL = 1e-9


def ik_all(
    arm: ArmModel, p: np.ndarray, q1_hint: np.ndarray | float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """All analytic IK solutions: ``(solutions (..., 4, 3), valid (..., 4))``.

    Solutions are ordered (elbow s3>0, rho>0), (s3>0, rho<0), (s3<0, rho>0),
    (s3<0, rho<0). Off the workspace shell |L2-L3| <= |p - (0,0,L1)| <= L2+L3
    every entry is invalid and its solution is zeros. On the shoulder axis
    (x = y = 0) q1 is free; ``q1_hint`` ``(...,)`` (rad) is used for it.
    Joint limits are *not* applied here (see :func:`ik_select`).
    """
    p = np.asarray(p, dtype=float)
    if p.shape[-1:] != (3,):
        raise ValueError(f"positions must have shape (..., 3), got {p.shape}")
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    zz = z - arm.L1
    L2, L3 = arm.L2, arm.L3
    finite = np.isfinite(x) & np.isfinite(y) & np.isfinite(z)
    x, y, zz = (np.where(finite, v, 0.0) for v in (x, y, zz))
    c3 = (x * x + y * y + zz * zz - L2 * L2 - L3 * L3) / (2 * L2 * L3)
    reachable = finite & (np.abs(c3) <= 1.0 + 1e-12)
    c3 = np.clip(c3, -1.0, 1.0)
    rho_abs = np.hypot(x, y)
    on_axis = rho_abs < SHOULDER_AXIS_TOL
    q1_hint = np.broadcast_to(np.asarray(q1_hint, dtype=float), x.shape)
    sols, valid = [], []
    for s3_sign in (1.0, -1.0):
        s3 = s3_sign * np.sqrt(1.0 - c3 * c3)
        q3 = np.arctan2(s3, c3)
        a, b = L2 + L3 * c3, L3 * s3
        d = a * a + b * b  # = L2² + L3² + 2 L2 L3 c3 > 0 unless L2 = L3 and folded
        d_ok = d > 1e-15
        d_safe = np.where(d_ok, d, 1.0)
        for rho_sign in (1.0, -1.0):
            rho = rho_sign * rho_abs
            s2 = (a * rho - b * zz) / d_safe
            c2 = (b * rho + a * zz) / d_safe
            q2 = np.arctan2(s2, c2)
            rho_safe = np.where(on_axis, 1.0, rho)
            q1 = np.where(on_axis, q1_hint, np.arctan2(x / rho_safe, -y / rho_safe))
            q = np.stack((q1, q2, q3), axis=-1)
            ok = reachable & d_ok
            sols.append(np.where(ok[..., None], q, 0.0))
            valid.append(ok)
    return np.stack(sols, axis=-2), np.stack(valid, axis=-1)


def within_limits(arm: ArmModel, q: np.ndarray, tol: float = 1e-12) -> np.ndarray:
    """``(...,)`` bool: every joint of ``q`` ``(..., 3)`` inside [q_min, q_max]."""
    q = np.asarray(q, dtype=float)
    return np.all((q >= arm.q_min - tol) & (q <= arm.q_max + tol), axis=-1)


def ik_select(
    arm: ArmModel, p: np.ndarray, q_current: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The selection rule: among IK solutions within the joint limits, the one
    closest (Euclidean, joint space) to ``q_current`` ``(..., 3)``.

    Returns ``(q (..., 3), ok (...,))``; where ``ok`` is False ``q`` is ``q_current``.
    """
    q_current = np.asarray(q_current, dtype=float)
    sols, valid = ik_all(arm, p, q1_hint=q_current[..., 0])
    valid = valid & within_limits(arm, sols)
    dist = np.linalg.norm(sols - q_current[..., None, :], axis=-1)
    dist = np.where(valid, dist, np.inf)
    best = np.argmin(dist, axis=-1)
    q = np.take_along_axis(sols, best[..., None, None], axis=-2)[..., 0, :]
    ok = np.any(valid, axis=-1)
    return np.where(ok[..., None], q, q_current), ok


def inverse_kinematics(
    arm: ArmModel, p: np.ndarray, q_current: np.ndarray | None = None
) -> np.ndarray | None:
    """One point: the selected IK solution ``(3,)`` or ``None`` when none is reachable."""
    p = np.asarray(p, dtype=float)
    if p.shape != (3,):
        raise ValueError(f"inverse_kinematics takes one point of shape (3,), got {p.shape}")
    qc = np.zeros(3) if q_current is None else np.asarray(q_current, dtype=float)
    q, ok = ik_select(arm, p, qc)
    return q if bool(ok) else None


def in_workspace_sphere(arm: ArmModel, p: np.ndarray) -> np.ndarray:
    """``(...,)`` bool: inside the strategies' workspace, the ball of radius L2+L3 at (0,0,L1).

    This over-approximates the reachable set (joint limits cut it); see :func:`reachable`.
    """
    p = np.asarray(p, dtype=float)
    d = p - arm.shoulder
    with np.errstate(invalid="ignore"):
        return np.einsum("...i,...i->...", d, d) <= arm.reach**2


def reachable(arm: ArmModel, p: np.ndarray) -> np.ndarray:
    """``(...,)`` bool: some IK solution of ``p`` lies within the joint limits."""
    sols, valid = ik_all(arm, p)
    return np.any(valid & within_limits(arm, sols), axis=-1)


def clik_solve(
    arm: ArmModel,
    p: np.ndarray,
    q0: np.ndarray,
    *,
    gain: float = 1.0,
    damping: float = 1e-2,
    tol: float = 1e-9,
    max_iter: int = 200,
) -> tuple[np.ndarray, np.ndarray]:
    """Closed-loop (numerical) IK: iterate q += J*(q) K e with damped least squares.

    ``p`` ``(..., 3)`` m, ``q0`` ``(..., 3)`` rad. Returns ``(q, converged)``;
    joint limits are enforced by clipping each iterate. Used as the reference
    the analytic IK is checked against, and where a numerical IK is wanted.
    """
    p = np.asarray(p, dtype=float)
    q = np.array(np.broadcast_to(q0, p.shape), dtype=float)
    eye = np.eye(3)
    for _ in range(max_iter):
        e = p - forward(arm, q)
        if np.all(np.linalg.norm(e, axis=-1) < tol):
            break
        j = jacobian(arm, q)
        jt = np.swapaxes(j, -1, -2)
        dq = jt @ np.linalg.solve(j @ jt + damping**2 * eye, (gain * e)[..., None])
        q = np.clip(q + dq[..., 0], arm.q_min, arm.q_max)
    converged = np.linalg.norm(p - forward(arm, q), axis=-1) < max(tol * 1e3, 1e-6)
    return q, converged
