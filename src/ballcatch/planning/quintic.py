"""Quintic polynomial s(t) = A t⁵ + B t⁴ + C t³ + D t² + E t + F (SPEC §8).

The six coefficients of each joint solve the 6×6 linear system that imposes
position, velocity and acceleration at t = 0 and t = T. Rest to rest it is
Δq·(10τ³ − 15τ⁴ + 6τ⁵), τ = t/T, with peak velocity 15/8·Δq/T (at τ = 1/2) and
peak acceleration 10/√3·Δq/T² (at τ = (3 − √3)/6).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike

from ballcatch.planning.base import (
    boundary_rates,
    clamp_times,
    joint_vector,
    positive_scalar,
    positive_vector,
)

#: Peak |velocity| and |acceleration| of the rest-to-rest quintic, in units of Δq/T and Δq/T².
REST_PEAK_VELOCITY = 15.0 / 8.0
REST_PEAK_ACCELERATION = 10.0 / np.sqrt(3.0)


def boundary_matrix(duration) -> np.ndarray:
    """The 6×6 matrix M with M·[A..F] = [p(0), v(0), a(0), p(T), v(T), a(T)]; ``(..., 6, 6)``."""
    T = np.asarray(duration, dtype=float)
    one, zero = np.ones_like(T), np.zeros_like(T)
    rows = [
        [zero, zero, zero, zero, zero, one],
        [zero, zero, zero, zero, one, zero],
        [zero, zero, zero, 2 * one, zero, zero],
        [T**5, T**4, T**3, T**2, T, one],
        [5 * T**4, 4 * T**3, 3 * T**2, 2 * T, one, zero],
        [20 * T**3, 12 * T**2, 6 * T, 2 * one, zero, zero],
    ]
    return np.moveaxis(np.array(rows, dtype=float), (0, 1), (-2, -1))


def solve_coefficients(duration, q0, qf, v0, vf, a0, af) -> np.ndarray:
    """Coefficients ``(..., 6, n)`` (highest power first) for boundary values ``(n,)`` each."""
    rhs = np.stack([q0, v0, a0, qf, vf, af])  # (6, n)
    M = boundary_matrix(duration)
    return np.linalg.solve(M, np.broadcast_to(rhs, M.shape[:-2] + rhs.shape))


def _evaluate(coeffs: np.ndarray, t: np.ndarray):
    """pos, vel, acc of coefficients ``(6, n)`` at ``t`` ``(..., 1)``: each ``(..., n)``."""
    A, B, C, D, E, F = coeffs
    pos = ((((A * t + B) * t + C) * t + D) * t + E) * t + F
    vel = (((5 * A * t + 4 * B) * t + 3 * C) * t + 2 * D) * t + E
    acc = ((20 * A * t + 12 * B) * t + 6 * C) * t + 2 * D
    return pos, vel, acc


@dataclass(frozen=True)
class QuinticTrajectory:
    """A quintic per joint: ``coeffs`` ``(6, n)`` [A..F] in rad/s^k, over ``duration`` s."""

    coeffs: np.ndarray
    duration: float

    @property
    def n_joints(self) -> int:
        return self.coeffs.shape[1]

    def sample(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(pos, vel, acc)`` at times ``t`` ``(...,)`` s, each ``(..., n)``; t clamped."""
        return _evaluate(self.coeffs, clamp_times(t, self.duration)[..., None])

    def peaks(self) -> tuple[np.ndarray, np.ndarray]:
        """Exact max |velocity| and max |acceleration| over [0, T], each ``(n,)``."""
        T = self.duration
        vpk, apk = np.zeros(self.n_joints), np.zeros(self.n_joints)
        for j in range(self.n_joints):
            p = self.coeffs[:, j]
            v, a = np.polyder(p), np.polyder(p, 2)
            for out, poly, crit in ((vpk, v, a), (apk, a, np.polyder(a))):
                ts = [0.0, T]
                if np.any(crit != 0):
                    r = np.roots(np.trim_zeros(crit, "f"))
                    ts += [x.real for x in r if abs(x.imag) < 1e-9 and 0 < x.real < T]
                out[j] = np.max(np.abs(np.polyval(poly, np.array(ts))))
        return vpk, apk


@dataclass(frozen=True)
class QuinticPlanner:
    """Quintic over ``duration`` s, or the shortest duration within ``vmax``/``amax``.

    ``vmax`` (rad/s) and ``amax`` (rad/s²): scalars or ``(n,)``; either or both.
    Rest to rest the shortest duration is closed form,
    T = max_i max(15/8·|Δq_i|/vmax_i, sqrt(10/√3·|Δq_i|/amax_i)); with non-zero
    boundary rates it is searched (log grid over [1 ms, 100 s], then bisection)
    and a ``ValueError`` says when no duration satisfies the limits. One duration
    for all joints: the slowest joint sets it.
    """

    duration: float | None = None
    vmax: ArrayLike | None = None
    amax: ArrayLike | None = None

    name: ClassVar[str] = "quintic"
    accepts_boundary_rates: ClassVar[bool] = True

    def __post_init__(self) -> None:
        if self.duration is not None:
            if self.vmax is not None or self.amax is not None:
                raise ValueError("quintic planner: give duration, or vmax/amax, not both")
            object.__setattr__(self, "duration", positive_scalar("duration", self.duration))
        elif self.vmax is None and self.amax is None:
            raise ValueError("quintic planner: give a duration or vmax and/or amax")

    def plan(self, q0, qf, *, v0=None, vf=None, a0=None, af=None) -> QuinticTrajectory:
        q0 = joint_vector("q0", q0)
        n = q0.size
        qf = joint_vector("qf", qf, n)
        r = boundary_rates(n, v0=v0, vf=vf, a0=a0, af=af)
        T = self.duration if self.duration is not None else self._shortest(q0, qf, r)
        if T == 0.0:
            coeffs = np.zeros((6, n))
            coeffs[5] = q0
            return QuinticTrajectory(coeffs, 0.0)
        return QuinticTrajectory(solve_coefficients(T, q0, qf, **r), float(T))

    def _limits(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        inf = np.full(n, np.inf)
        vmax = inf if self.vmax is None else positive_vector("vmax", self.vmax, n)
        amax = inf if self.amax is None else positive_vector("amax", self.amax, n)
        return vmax, amax

    def _shortest(self, q0, qf, r) -> float:
        vmax, amax = self._limits(q0.size)
        dq = np.abs(qf - q0)
        rest = max(
            float(np.max(REST_PEAK_VELOCITY * dq / vmax)),
            float(np.max(np.sqrt(REST_PEAK_ACCELERATION * dq / amax))),
        )
        if all(not np.any(v) for v in r.values()):
            return rest
        return _search_duration(q0, qf, r, vmax, amax)


def _feasible(coeffs: np.ndarray, T: np.ndarray, vmax, amax, n_grid: int = 257) -> np.ndarray:
    """Grid test of |v| <= vmax and |a| <= amax for coefficient sets ``(K, 6, n)``: ``(K,)``."""
    tau = np.linspace(0.0, 1.0, n_grid)
    t = (T[:, None] * tau)[..., None]  # (K, G, 1)
    c = np.moveaxis(coeffs, 1, 0)[:, :, None, :]  # (6, K, 1, n)
    _, vel, acc = _evaluate(c, t)
    tol = 1 + 1e-9
    return np.all((np.abs(vel) <= vmax * tol) & (np.abs(acc) <= amax * tol), axis=(1, 2))


def _search_duration(q0, qf, r, vmax, amax) -> float:
    """Shortest feasible T: a coarse grid scan, then bisection with the exact peaks."""

    def exact_ok(T: float) -> bool:
        vpk, apk = QuinticTrajectory(solve_coefficients(T, q0, qf, **r), T).peaks()
        return bool(np.all(vpk <= vmax * (1 + 1e-9)) and np.all(apk <= amax * (1 + 1e-9)))

    grid = np.geomspace(1e-3, 100.0, 241)
    ok = _feasible(solve_coefficients(grid, q0, qf, **r), grid, vmax, amax)
    k = next((int(i) for i in np.flatnonzero(ok) if exact_ok(float(grid[i]))), None)
    if k is None:
        raise ValueError(
            "quintic planner: no duration in [0.001, 100] s keeps |v| <= vmax and |a| <= amax "
            "from these boundary velocities/accelerations"
        )
    hi = float(grid[k])
    if k == 0:
        return hi
    lo = float(grid[k - 1])
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if exact_ok(mid):
            hi = mid
        else:
            lo = mid
    return hi
