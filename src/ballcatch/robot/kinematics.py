"""Kinematics of the 3-DOF catching arm (SPEC §3.2), batched over leading axes.

Joint vectors ``q`` are ``(..., 3)`` arrays ``(q1, q2, q3)`` in rad; positions
are ``(..., 3)`` arrays in the world (= robot base) frame, m. One configuration
is a batch of one: every function accepts any leading shape.

    r = L2 sin q2 + L3 sin(q2 + q3)          (signed radial reach)
    x = sin q1 r,  y = -cos q1 r,  z = L1 + L2 cos q2 + L3 cos(q2 + q3)
"""

from __future__ import annotations

import enum

import numpy as np

from ballcatch.robot.arm import ArmModel


def _split(q: np.ndarray):
    q = np.asarray(q, dtype=float)
    if q.shape[-1:] != (3,):
        raise ValueError(f"joint vectors must have shape (..., 3), got {q.shape}")
    return q[..., 0], q[..., 1], q[..., 2]


def forward(arm: ArmModel, q: np.ndarray) -> np.ndarray:
    """End-effector position ``(..., 3)`` (m, world) of joint vectors ``q`` ``(..., 3)`` (rad)."""
    q1, q2, q3 = _split(q)
    q23 = q2 + q3
    r = arm.L2 * np.sin(q2) + arm.L3 * np.sin(q23)
    return np.stack(
        (np.sin(q1) * r, -np.cos(q1) * r, arm.L1 + arm.L2 * np.cos(q2) + arm.L3 * np.cos(q23)),
        axis=-1,
    )


def radial_reach(arm: ArmModel, q: np.ndarray) -> np.ndarray:
    """Signed radial reach r ``(...,)`` (m): distance of the end-effector from the z axis."""
    _, q2, q3 = _split(q)
    return arm.L2 * np.sin(q2) + arm.L3 * np.sin(q2 + q3)


def jacobian(arm: ArmModel, q: np.ndarray) -> np.ndarray:
    """Analytic Jacobian d(x, y, z)/d(q1, q2, q3), shape ``(..., 3, 3)`` (m/rad)."""
    q1, q2, q3 = _split(q)
    s1, c1 = np.sin(q1), np.cos(q1)
    q23 = q2 + q3
    s23, c23 = np.sin(q23), np.cos(q23)
    r = arm.L2 * np.sin(q2) + arm.L3 * s23
    a = arm.L2 * np.cos(q2) + arm.L3 * c23
    zero = np.zeros_like(r)
    return np.stack(
        (
            np.stack((c1 * r, s1 * a, arm.L3 * s1 * c23), axis=-1),
            np.stack((s1 * r, -c1 * a, -arm.L3 * c1 * c23), axis=-1),
            np.stack((zero, -r, -arm.L3 * s23), axis=-1),
        ),
        axis=-2,
    )


def det_jacobian(arm: ArmModel, q: np.ndarray) -> np.ndarray:
    """det J ``(...,)`` (m^3) = L2 L3 sin(q3) r with the Jacobian of :func:`jacobian`."""
    _, _, q3 = _split(q)
    return arm.L2 * arm.L3 * np.sin(q3) * radial_reach(arm, q)


def manipulability(arm: ArmModel, q: np.ndarray) -> np.ndarray:
    """Yoshikawa manipulability w = |det J| ``(...,)`` (m^3); J is square here."""
    return np.abs(det_jacobian(arm, q))


def manipulability_optimum(arm: ArmModel) -> tuple[float, float, float]:
    """(q2*, q3*, w*): the maximum of w over (q2, q3), positive-angle branch (SPEC §3.2).

    cos q3* = (sqrt((L2²+L3²)² + 12 L2² L3²) - (L2²+L3²)) / (6 L2 L3),
    tan q2* = (L2 + L3 cos q3*) / (L3 sin q3*).
    """
    L2, L3 = arm.L2, arm.L3
    k = L2**2 + L3**2
    c3 = (np.sqrt(k**2 + 12 * L2**2 * L3**2) - k) / (6 * L2 * L3)
    q3 = float(np.arccos(c3))
    q2 = float(np.arctan2(L2 + L3 * c3, L3 * np.sin(q3)))
    w = float(manipulability(arm, np.array([0.0, q2, q3])))
    return q2, q3, w


def manipulability_pose(arm: ArmModel) -> np.ndarray:
    """The study's manipulability start pose q = (0, -q2*, -q3*) (rad), leaning towards +y."""
    q2, q3, _ = manipulability_optimum(arm)
    return np.array([0.0, -q2, -q3])


def inverse_jacobian(arm: ArmModel, q: np.ndarray) -> np.ndarray:
    """Closed-form J^-1 ``(..., 3, 3)`` (rad/m); entries blow up at singularities.

    With u = (s1, -c1, 0) the radial and t = (c1, s1, 0) the tangential unit vector:
    row 1 = t / r; row 2 = (s23 u + c23 e_z) / (L2 s3); row 3 = -(r u + a e_z) / (L2 L3 s3),
    a = L2 c2 + L3 c23. Callers must keep away from s3 = 0 and r = 0 (see
    :func:`singularity`); the result there is inf, never silently wrong.
    """
    q1, q2, q3 = _split(q)
    s1, c1 = np.sin(q1), np.cos(q1)
    q23 = q2 + q3
    s23, c23 = np.sin(q23), np.cos(q23)
    s3 = np.sin(q3)
    r = arm.L2 * np.sin(q2) + arm.L3 * s23
    a = arm.L2 * np.cos(q2) + arm.L3 * c23
    zero = np.zeros_like(r)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv_r = 1.0 / r
        inv_e = 1.0 / (arm.L2 * s3)
        inv_e3 = inv_e / arm.L3
        rows = (
            np.stack((c1 * inv_r, s1 * inv_r, zero), axis=-1),
            np.stack((s23 * s1 * inv_e, -s23 * c1 * inv_e, c23 * inv_e), axis=-1),
            np.stack((-r * s1 * inv_e3, r * c1 * inv_e3, -a * inv_e3), axis=-1),
        )
    return np.stack(rows, axis=-2)


class Singularity(enum.IntFlag):
    """Which singularities a configuration is near (flags combine)."""

    NONE = 0
    ELBOW = 1  # sin q3 = 0: arm stretched or folded
    SHOULDER = 2  # r = 0: end-effector on the z0 axis, q1 has no effect


def singularity(
    arm: ArmModel, q: np.ndarray, *, elbow_tol: float = 1e-3, shoulder_tol: float = 1e-3
) -> np.ndarray:
    """Singularity flags ``(...,)`` (int, :class:`Singularity`) for joint vectors ``q``.

    ``elbow_tol`` bounds |sin q3| (dimensionless), ``shoulder_tol`` bounds |r| (m).
    """
    _, _, q3 = _split(q)
    flags = np.where(np.abs(np.sin(q3)) < elbow_tol, int(Singularity.ELBOW), 0)
    flags = flags | np.where(
        np.abs(radial_reach(arm, q)) < shoulder_tol, int(Singularity.SHOULDER), 0
    )
    return flags


def numeric_jacobian(fun, q: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    """Central-difference Jacobian of ``fun: (..., n) -> (..., m)``, shape ``(..., m, n)``."""
    q = np.asarray(q, dtype=float)
    cols = []
    for i in range(q.shape[-1]):
        dq = np.zeros(q.shape[-1])
        dq[i] = eps
        cols.append((fun(q + dq) - fun(q - dq)) / (2 * eps))
    return np.stack(cols, axis=-1)
