"""The kinematic feasibility bound: could ANY motion within the limits catch this throw?

For a throw, a start pose ``q0`` and a limit set, the arm can be at joint
vector ``q`` at time ``t`` only if ``q`` lies in the *reach box*

    Q(t) = [q_min, q_max] ∩ { q : |q_i − q0_i| <= s_i(t) for every joint i },

with ``s_i(t) = qdot_max_i t`` (speed limits only: joints move independently,
so every point of the box is reachable at time ``t``) or, with acceleration
limits, the largest displacement from rest without a final-velocity
constraint: ``a t²/2`` up to ``t = v/a``, then ``v t − v²/(2a)`` (passing
through the ball at speed is allowed, so the rest-to-rest time would *not*
bound catching). The simulator counts a catch at a physics step ``t`` (1 ms)
when the ball centre ``p(t)`` is within the capture radius ``R`` of the
end-effector. So a throw is *feasible* iff at some step ``t`` up to the
ball's landing

    D(t) = min_{q ∈ Q(t)} ‖FK(q) − p(t)‖ <= R,

and the earliest such ``t`` is the earliest possible catch time. This module
computes ``D(t)`` exactly, in closed form (:func:`min_distance_to_box`), for
every 1 ms sample of every throw at once: no catch the simulator reports can
be on an infeasible throw or earlier than the earliest time (its joint
motion stays in ``Q(t)``: speed-limited, clamped to the limits).

The ball path is the one the simulator uses: the parabola, or with a drag
ball (``config.drag``) the same RK4 table sampled at the 1 ms steps. An
optional perception delay ``start_delay`` (s) keeps the joints still until
then: ``s_i(t) = reach_displacement(max(t − delay, 0))``.

Exact minimum over the box. With the ball in cylindrical coordinates
(ρ, ψ, z) — x = ρ sin ψ, y = −ρ cos ψ — and the arm's signed reach r,
‖FK(q) − p‖² = r² + ρ² − 2 r ρ cos(q1 − ψ) + (z_e − z)², linear in
c = cos(q1 − ψ); so over the q1 interval the minimum is at c_min or c_max
(the extreme cosines on the interval), and for each the problem is planar:
the distance from the point (ρ c, z − L1) to the image of the (q2, q3)
box under the planar two-link map, plus ρ²(1 − c²). A smooth function's
minimum over a box is at an interior critical point or on the boundary; the
interior critical points are the exact solutions (planar IK inside the box:
distance 0) and the stretched arm q3 = 0 (the gradient J^T(F − p) vanishes
with F ≠ p only where sin q3 = 0); every boundary edge and the q3 = 0 curve
trace circular arcs, whose distance to a point is closed-form.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ballcatch.robot.arm import ArmModel
from ballcatch.sim import SimConfig, TrialBatch, end_times
from ballcatch.throws.drag import drag_trajectory
from ballcatch.throws.projectile import position

TWO_PI = 2.0 * np.pi
#: Slack (rad) when testing whether an IK solution lies in the reach box.
ANGLE_TOL = 1e-12
#: Slack (m) on the capture radius, absorbing rounding between this exact
#: minimum and the simulator's step-by-step distances (keeps the bound an upper bound).
DISTANCE_TOL = 1e-9


def reach_displacement(t: np.ndarray, max_speed: np.ndarray,
                       max_accel: np.ndarray | None = None) -> np.ndarray:
    """Largest joint displacement ``(..., 3)`` (rad) reachable from rest in time ``t`` (s).

    ``t`` ``(...,)`` s; ``max_speed`` ``(3,)`` rad/s; ``max_accel`` ``(3,)`` rad/s² (inf:
    unlimited) or None.
    No final-velocity constraint (the arm may pass through the ball).
    """
    t = np.asarray(t, dtype=float)[..., None]
    v = np.asarray(max_speed, dtype=float)
    if max_accel is None:
        return v * t
    a = np.asarray(max_accel, dtype=float)  # inf: no acceleration limit on that joint
    with np.errstate(invalid="ignore"):
        ramp = np.where(t <= v / a, 0.5 * a * t * t, v * t - v * v / (2.0 * a))
    return np.where(np.isinf(a), v * t, ramp)


def _cos_range(lo: np.ndarray, hi: np.ndarray, psi: np.ndarray):
    """Min and max of cos(q − ψ) over q ∈ [lo, hi]."""
    width = hi - lo
    has_max = np.mod(psi - lo, TWO_PI) <= width
    has_min = np.mod(psi + np.pi - lo, TWO_PI) <= width
    ca, cb = np.cos(lo - psi), np.cos(hi - psi)
    return (np.where(has_min, -1.0, np.minimum(ca, cb)),
            np.where(has_max, 1.0, np.maximum(ca, cb)))


def _arc_distance(pr, pz, cr, cz, radius, a0, a1):
    """Distance from planar points (pr, pz) to the arc {C + radius (sin a, cos a), a ∈ [a0, a1]}."""
    dr, dz = pr - cr, pz - cz
    in_range = np.mod(np.arctan2(dr, dz) - a0, TWO_PI) <= (a1 - a0)
    to_circle = np.abs(np.hypot(dr, dz) - radius)
    e0 = np.hypot(dr - radius * np.sin(a0), dz - radius * np.cos(a0))
    e1 = np.hypot(dr - radius * np.sin(a1), dz - radius * np.cos(a1))
    return np.where(in_range, to_circle, np.minimum(e0, e1))


def planar_distance(L2: float, L3: float, pr, pz, lo2, hi2, lo3, hi3) -> np.ndarray:
    """Exact distance from planar points to the image of the box [lo2, hi2] x [lo3, hi3].

    The planar arm is F(q2, q3) = (L2 sin q2 + L3 sin(q2+q3), L2 cos q2 + L3 cos(q2+q3))
    (radial, height above the shoulder), m. All arguments broadcast; angles rad,
    with the q3 range inside (−π, π).
    """
    n2 = pr * pr + pz * pz
    c3 = (n2 - L2 * L2 - L3 * L3) / (2.0 * L2 * L3)
    ok = np.abs(c3) <= 1.0
    c3 = np.clip(c3, -1.0, 1.0)
    base = np.arctan2(pr, pz)
    inside = np.zeros(np.broadcast(pr, pz, lo2, lo3).shape, dtype=bool)
    for sign in (1.0, -1.0):
        s3 = sign * np.sqrt(1.0 - c3 * c3)
        q3 = np.arctan2(s3, c3)
        q2 = np.mod(base - np.arctan2(L3 * s3, L2 + L3 * c3) + np.pi, TWO_PI) - np.pi
        inside |= ok & (q2 >= lo2 - ANGLE_TOL) & (q2 <= hi2 + ANGLE_TOL) \
            & (q3 >= lo3 - ANGLE_TOL) & (q3 <= hi3 + ANGLE_TOL)
    d = np.full(inside.shape, np.inf)
    for a in (lo2, hi2):  # q2 fixed: the forearm sweeps a circle about the elbow
        d = np.minimum(d, _arc_distance(pr, pz, L2 * np.sin(a), L2 * np.cos(a), L3,
                                        a + lo3, a + hi3))
    for b, use in ((lo3, True), (hi3, True), (0.0, (lo3 <= 0.0) & (hi3 >= 0.0))):
        # q3 fixed (an edge, or the stretched arm): a circle about the shoulder.
        radius = np.sqrt(L2 * L2 + L3 * L3 + 2.0 * L2 * L3 * np.cos(b))
        beta = np.arctan2(L3 * np.sin(b), L2 + L3 * np.cos(b))
        arc = _arc_distance(pr, pz, 0.0, 0.0, radius, lo2 + beta, hi2 + beta)
        d = np.minimum(d, np.where(use, arc, np.inf))
    return np.where(inside, 0.0, d)


def min_distance_to_box(arm: ArmModel, p: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``(...,)`` m: exact min over q ∈ [lo, hi] of ‖FK(q) − p‖.

    ``p`` ``(..., 3)`` m world; ``lo``, ``hi`` ``(..., 3)`` rad joint boxes
    (lo <= hi, q3 range inside (−π, π)).
    """
    p = np.asarray(p, dtype=float)
    x, y, z = p[..., 0], p[..., 1], p[..., 2] - arm.L1
    rho = np.hypot(x, y)
    psi = np.arctan2(x, -y)
    cmin, cmax = _cos_range(lo[..., 0], hi[..., 0], psi)
    best = np.full(rho.shape, np.inf)
    for c in (cmin, cmax):
        d = planar_distance(arm.L2, arm.L3, rho * c, z, lo[..., 1], hi[..., 1],
                            lo[..., 2], hi[..., 2])
        best = np.minimum(best, d * d + rho * rho * np.maximum(1.0 - c * c, 0.0))
    return np.sqrt(best)


@dataclass(frozen=True, eq=False)
class Feasibility:
    """The bound for M throws under C (start pose, limit set) combinations.

    ``feasible`` ``(M, C)``: some motion within the limits brings the
    end-effector within the capture radius of the ball centre before it lands.
    ``earliest_time`` ``(M, C)`` s: the first 1 ms step where it can (NaN where
    infeasible). ``path_time`` ``(M, C)`` s: the first step where the
    end-effector can be exactly on the ball's path (radius 0; NaN where never).
    ``end_time`` ``(M,)`` s: when the ball lands (the simulator's end).
    """

    feasible: np.ndarray
    earliest_time: np.ndarray
    path_time: np.ndarray
    end_time: np.ndarray


def ball_path(p0: np.ndarray, v: np.ndarray, ts: np.ndarray, cfg: SimConfig) -> np.ndarray:
    """``(M, T, 3)`` m: the true ball centres of throws ``p0``, ``v`` ``(M, 3)`` at times
    ``ts`` ``(T,)`` s — the parabola, or the simulator's drag table when ``cfg.drag`` is set."""
    if cfg.drag is None:
        m = p0.shape[0]
        return position(p0[:, None, :], v[:, None, :], np.broadcast_to(ts, (m, ts.size)), cfg.g)
    table, _ = drag_trajectory(p0, v, ts, cfg.drag, g=cfg.g)  # (T, M, 3)
    return np.ascontiguousarray(np.swapaxes(table, 0, 1))


def feasibility(arm: ArmModel, p0: np.ndarray, v: np.ndarray, q0: np.ndarray,
                max_speed: np.ndarray, max_accel: np.ndarray | None = None, *,
                config: SimConfig | None = None,
                start_delay: float | np.ndarray = 0.0) -> Feasibility:
    """The feasibility bound for throws ``p0``, ``v`` ``(M, 3)`` (m, m/s, world).

    ``q0`` ``(C, 3)`` rad start poses, ``max_speed`` ``(C, 3)`` rad/s and
    ``max_accel`` ``(C, 3)`` rad/s² (or None) per combination; joint-position
    limits from ``arm``. ``config`` supplies the capture radius, physics step,
    gravity, ``t_max`` and the ball's drag exactly as the simulator uses them.
    ``start_delay`` scalar or ``(C,)`` s >= 0: the joints may only move after it.
    """
    cfg = config or SimConfig(arm=arm)
    p0 = np.asarray(p0, dtype=float)
    v = np.asarray(v, dtype=float)
    q0 = np.atleast_2d(np.asarray(q0, dtype=float))
    max_speed = np.broadcast_to(np.asarray(max_speed, dtype=float), q0.shape)
    if max_accel is not None:
        max_accel = np.broadcast_to(np.asarray(max_accel, dtype=float), q0.shape)
    m, n_combo = p0.shape[0], q0.shape[0]
    delay = np.broadcast_to(np.asarray(start_delay, dtype=float), (n_combo,))
    if not np.all(np.isfinite(delay) & (delay >= 0)):
        raise ValueError(f"start_delay must be finite and >= 0 s, got {start_delay!r}")
    dt, R = cfg.physics_step, cfg.capture_radius
    dummy = TrialBatch(p0=p0, v=v, q0=np.zeros((m, 3)), max_speed=np.ones((m, 3)),
                       noise=np.zeros(m), seed=np.zeros(m, np.uint64))
    t_end = end_times(dummy, cfg)
    end_step = np.floor(t_end / dt + 1e-9).astype(np.int64)
    steps = np.arange(int(end_step.max()) + 1 if m else 0, dtype=np.int64)
    ts = steps * dt
    ball = ball_path(p0, v, ts, cfg)
    # Only samples within reach (+ R) of the shoulder can be reached at all.
    d_sh = np.linalg.norm(ball - arm.shoulder, axis=-1)
    cand = (steps[None, :] <= end_step[:, None]) & (d_sh <= arm.reach + R + 1e-6)
    im, ik = np.nonzero(cand)  # row-major: sorted by throw, then time
    pts = ball[im, ik]
    feasible = np.zeros((m, n_combo), dtype=bool)
    earliest = np.full((m, n_combo), np.nan)
    path_t = np.full((m, n_combo), np.nan)
    for c in range(n_combo):
        s = reach_displacement(np.maximum(ts[ik] - delay[c], 0.0), max_speed[c],
                               None if max_accel is None else max_accel[c])
        lo = np.maximum(arm.q_min, np.minimum(q0[c] - s, arm.q_max))
        hi = np.minimum(arm.q_max, np.maximum(q0[c] + s, arm.q_min))
        dist = min_distance_to_box(arm, pts, lo, hi)
        for hit, out in ((dist <= R + DISTANCE_TOL, earliest), (dist <= DISTANCE_TOL, path_t)):
            first = np.full(m, np.iinfo(np.int64).max)
            np.minimum.at(first, im[hit], ik[hit])
            found = first < np.iinfo(np.int64).max
            out[found, c] = ts[first[found]]
        feasible[:, c] = np.isfinite(earliest[:, c])
    return Feasibility(feasible=feasible, earliest_time=earliest, path_time=path_t,
                       end_time=t_end)
