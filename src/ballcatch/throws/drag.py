"""The thrown ball with quadratic air drag (SPEC §2 extension).

    dp/dt = v,   dv/dt = -g e_z - k |v| v,   k = rho Cd A / (2 m)   (1/m)

with A = pi r² the ball's cross-section. World frame, z up; positions m,
velocities m/s, times s. Integration is classical RK4 at a fixed step over
stacked states ``(N, 3)``: every operation is elementwise per trial, so a
batch gives bit-identical results to the same trials integrated one at a time.
With k = 0 RK4 is exact for the parabola (up to rounding).

Ball presets (``BALLS``), Cd = 0.5, rho = 1.2 kg/m³:

* ``tennis``: m = 0.057 kg, r = 0.0335 m (ITF: 56.0–59.4 g, 6.54–6.86 cm
  diameter) -> k ≈ 0.0186 1/m; drag/gravity ≈ 0.07 at 6 m/s.
* ``foam``: a light foam ball, m = 0.010 kg, r = 0.035 m (7 cm soft foam
  ball) -> k ≈ 0.115 1/m; drag/gravity ≈ 0.42 at 6 m/s.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np

from ballcatch.throws.projectile import G

#: Air density (kg/m³) and the drag coefficient of a sphere in the subcritical range.
RHO_AIR = 1.2
CD_SPHERE = 0.5
#: Default RK4 step (s) of :func:`drag_trajectory`.
DRAG_STEP = 1e-3


@dataclass(frozen=True)
class DragModel:
    """A spherical ball in air: ``mass`` (kg), ``radius`` (m), ``cd`` (-), ``rho`` (kg/m³)."""

    mass: float
    radius: float
    cd: float = CD_SPHERE
    rho: float = RHO_AIR

    def __post_init__(self) -> None:
        for name in ("mass", "radius"):
            val = getattr(self, name)
            if not (isinstance(val, numbers.Real) and math.isfinite(val) and float(val) > 0):
                raise ValueError(f"DragModel.{name} must be a positive finite number, got {val!r}")
        for name in ("cd", "rho"):
            val = getattr(self, name)
            if not (isinstance(val, numbers.Real) and math.isfinite(val) and float(val) >= 0):
                raise ValueError(f"DragModel.{name} must be a finite number >= 0, got {val!r}")

    @property
    def area(self) -> float:
        """Cross-section pi r² (m²)."""
        return math.pi * self.radius**2

    @property
    def k(self) -> float:
        """Drag constant rho Cd A / (2 m) (1/m): drag deceleration = k |v|²."""
        return self.rho * self.cd * self.area / (2.0 * self.mass)


#: Ball presets (see the module docstring).
BALLS: dict[str, DragModel] = {
    "tennis": DragModel(mass=0.057, radius=0.0335),
    "foam": DragModel(mass=0.010, radius=0.035),
}


def drag_model(ball: str | DragModel) -> DragModel:
    """A :class:`DragModel` from a preset name or a model (returned as is)."""
    if isinstance(ball, DragModel):
        return ball
    try:
        return BALLS[ball]
    except (KeyError, TypeError):
        raise ValueError(f"unknown ball {ball!r}; valid: {', '.join(BALLS)}") from None


def drag_acceleration(v: np.ndarray, k: np.ndarray | float, g: float = G) -> np.ndarray:
    """Acceleration ``(..., 3)`` (m/s², world) of a ball moving at ``v`` ``(..., 3)`` m/s.

    ``k`` (1/m): scalar or ``(...)``, broadcast against ``v[..., 0]``.
    """
    vx, vy, vz = v[..., 0], v[..., 1], v[..., 2]
    a = v * (-np.asarray(k) * np.sqrt(vx * vx + vy * vy + vz * vz))[..., None]
    a[..., 2] -= g
    return a


def rk4_step(p: np.ndarray, v: np.ndarray, h: np.ndarray | float, k: np.ndarray | float,
             g: float = G) -> tuple[np.ndarray, np.ndarray]:
    """One RK4 step of length ``h`` (s; scalar or ``(...)``) from ``p``, ``v`` ``(..., 3)``.

    Returns the new ``(p, v)``, each ``(..., 3)`` (m, m/s).
    """
    h = np.asarray(h, dtype=float)[..., None] if np.ndim(h) else float(h)
    a1 = drag_acceleration(v, k, g)
    v2 = v + 0.5 * h * a1
    a2 = drag_acceleration(v2, k, g)
    v3 = v + 0.5 * h * a2
    a3 = drag_acceleration(v3, k, g)
    v4 = v + h * a3
    a4 = drag_acceleration(v4, k, g)
    p_new = p + (h / 6.0) * (v + 2.0 * v2 + 2.0 * v3 + v4)
    v_new = v + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    return p_new, v_new


def drag_trajectory(p0: np.ndarray, v0: np.ndarray, t: np.ndarray, model: DragModel | str | float,
                    *, step: float = DRAG_STEP, g: float = G) -> tuple[np.ndarray, np.ndarray]:
    """Positions and velocities of N dragged balls at the times ``t``.

    ``p0`` ``(N, 3)`` m and ``v0`` ``(N, 3)`` m/s: release state (world) at t = 0.
    ``t`` ``(T,)`` s since release, non-decreasing, >= 0. ``model``: a
    :class:`DragModel`, a preset name, or k itself (1/m, scalar or ``(N,)``).
    ``step`` (s): the largest RK4 step; each interval between consecutive
    output times is split into equal steps no longer than ``step``, so the
    output times are hit exactly.

    Returns ``(positions (T, N, 3) m, velocities (T, N, 3) m/s)``.
    """
    p0 = np.asarray(p0, dtype=float)
    v0 = np.asarray(v0, dtype=float)
    t = np.asarray(t, dtype=float)
    if p0.ndim != 2 or p0.shape[-1] != 3 or v0.shape != p0.shape:
        raise ValueError(f"p0 and v0 must both be (N, 3), got {p0.shape} and {v0.shape}")
    if t.ndim != 1 or not np.all(np.isfinite(t)) or np.any(t < 0) or np.any(np.diff(t) < 0):
        raise ValueError("t must be a 1-D array of finite, non-decreasing times >= 0 s")
    if not (math.isfinite(step) and step > 0):
        raise ValueError(f"step must be a positive number of seconds, got {step!r}")
    k = model if isinstance(model, (int, float, np.ndarray)) else drag_model(model).k
    pos = np.empty((t.size,) + p0.shape)
    vel = np.empty_like(pos)
    p, v, now = p0.copy(), v0.copy(), 0.0
    for i, ti in enumerate(t):
        span = ti - now
        n_sub = int(math.ceil(span / step - 1e-9)) if span > 0 else 0
        for _ in range(n_sub):
            p, v = rk4_step(p, v, span / n_sub, k, g)
        now = ti
        pos[i], vel[i] = p, v
    return pos, vel


def drag_time_at_height(p0: np.ndarray, v0: np.ndarray, h: float, model: DragModel | str | float,
                        *, step: float = DRAG_STEP, t_max: float = 10.0, g: float = G
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """When each dragged ball descends through the height ``h`` (m).

    Integrates at ``step`` until z < h while falling, then refines the crossing
    on the cubic Hermite interpolant of the last step (Newton), whose error is
    far below the RK4 error. Returns ``(t (N,) s, position (N, 3) m, ok (N,))``;
    ``ok`` is False (t = 0, position zero) when the ball is not below ``h``,
    falling, by ``t_max``.
    """
    p = np.asarray(p0, dtype=float).copy()
    v = np.asarray(v0, dtype=float).copy()
    k = model if isinstance(model, (int, float, np.ndarray)) else drag_model(model).k
    n = p.shape[0]
    t_hit, p_hit, done = np.zeros(n), np.zeros((n, 3)), np.zeros(n, dtype=bool)
    for i in range(int(math.ceil(t_max / step))):
        p1, v1 = rk4_step(p, v, step, k, g)
        cross = ~done & (p1[:, 2] < h) & (v1[:, 2] < 0) & (p[:, 2] >= h)
        if cross.any():
            s = _hermite_root(p[cross, 2] - h, v[cross, 2], p1[cross, 2] - h, v1[cross, 2], step)
            t_hit[cross] = (i + s) * step
            p_hit[cross] = _hermite(p[cross], v[cross], p1[cross], v1[cross], step, s[:, None])
            done |= cross
        p, v = p1, v1
        if done.all():
            break
    return t_hit, p_hit, done


def _hermite(y0, d0, y1, d1, h, s):
    """Cubic Hermite interpolant at the fraction ``s`` of an interval of length ``h``."""
    s2, s3 = s * s, s * s * s
    return ((2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * h * d0
            + (-2 * s3 + 3 * s2) * y1 + (s3 - s2) * h * d1)


def _hermite_root(y0, d0, y1, d1, h):
    """Fraction s in [0, 1] where the Hermite interpolant crosses 0 (y0 >= 0 > y1)."""
    s = y0 / (y0 - y1)  # secant start
    for _ in range(8):
        f = _hermite(y0, d0, y1, d1, h, s)
        df = ((6 * s * s - 6 * s) * y0 + (3 * s * s - 4 * s + 1) * h * d0
              + (-6 * s * s + 6 * s) * y1 + (3 * s * s - 2 * s) * h * d1)
        s = np.clip(s - f / np.where(df != 0, df, 1.0), 0.0, 1.0)
    return s
