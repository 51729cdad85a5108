"""Prospective (time-to-contact) control of a free point "hand" (SPEC §7.4).

Per axis the hand is driven by

    a_e = alpha * v_req - beta * v_e,     v_req = (x_ball - x_e) / TTC

(ball minus hand: the source prints it the other way round, which moves the hand
away). TTC, the time to contact, is estimated from the recent past:

* TTC1 = d(t-1) / c(t-1) with the distance d(t-1) = ||x_ball(t-1) - x_e(t-1)|| and
  the closing speed c(t-1) = ||x_ball(t-1) - x_ball(t-2)|| / dt (the SPEC's literal
  formula, ``closing="ball_speed"``), or c(t-1) = (d(t-2) - d(t-1)) / dt, the rate
  at which the distance really shrinks (``closing="range_rate"``).
  ``distance="axis"`` replaces d by the distance from the ball to the hand's
  movement axis (or plane): only the components on the axes the hand does *not*
  move along count, so TTC becomes the time until the ball crosses the hand's line.
* TTC2 = (-x' + sqrt(x'^2 - 2 x'' x)) / x'' (:func:`ttc2`), the second-order
  estimate for a gap ``x < 0`` closing with rate ``x' > 0`` and constant ``x''``;
  the law feeds it x = -d(t-1) and minus the second-order backward differences
  of d at t-1 (:func:`ttc2_from_distances`).

Undefined TTC (behaviour chosen here, tested):

* not enough history (fewer than 2 past samples for TTC1, 3 for TTC2), zero
  closing speed (ball at rest), a distance that grows (``range_rate``: the ball
  moves away), a negative discriminant or a non-positive root of TTC2 -> TTC is
  reported as ``inf`` with ``ttc_valid = False`` and the required velocity is 0
  (the limit TTC -> +inf: no urgency, the damping term brakes the hand), or, with
  ``on_undefined="hold"``, the previous required velocity is kept;
* a valid TTC below ``ttc_min`` (default: one step, so v_req <= gap/dt, the
  differential-kinematics command of SPEC §3.3) is raised to ``ttc_min``.
No NaN is ever produced.

Gain switch: with ``d_switch`` set, the gains become ``alpha_near``/``beta_near``
from the first step at which the full hand-ball distance is *strictly* below
``d_switch`` and stay switched (latched) afterwards.

Integration is explicit (forward) Euler at step ``dt``:
x(k+1) = x(k) + dt v(k), v(k+1) = v(k) + dt a(k). The hand moves only along its
active axes (``axes`` mask); on the others it stays at its start coordinate.

Shapes: N hands (one gain set each) in D dimensions (D = 3 for the scenarios,
D = 2 for the xy gain sweep). Positions are (N, D) in m, velocities (N, D) in
m/s, world frame; a ball trajectory is (K+1, D) (shared by all hands) or
(K+1, N, D), sampled at t_k = k dt. Everything here is a pure function of arrays;
the arm version and the study call :func:`prospective_command` once per control
step with their own histories.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

TtcMode = Literal["ttc1", "ttc2"]
ClosingMode = Literal["ball_speed", "range_rate"]
DistanceMode = Literal["full", "axis"]
UndefinedMode = Literal["zero", "hold"]
CatchRule = Literal["segment", "sample"]

TTC_MODES: tuple[str, ...] = ("ttc1", "ttc2")
CLOSING_MODES: tuple[str, ...] = ("ball_speed", "range_rate")
DISTANCE_MODES: tuple[str, ...] = ("full", "axis")
UNDEFINED_MODES: tuple[str, ...] = ("zero", "hold")
CATCH_RULES: tuple[str, ...] = ("segment", "sample")

#: Closing speeds at or below this (m/s) count as zero: TTC undefined.
CLOSING_EPS = 1e-12


class TtcStatus(enum.IntEnum):
    """Why a TTC estimate is (not) usable, per hand and step."""

    VALID = 0
    NO_HISTORY = 1
    NOT_CLOSING = 2  # zero closing speed, or the distance grows
    NO_ROOT = 3  # TTC2: negative discriminant or no positive root


# plain ints for the hot loop (enum attribute access is slow)
_VALID, _NO_HISTORY, _NOT_CLOSING, _NO_ROOT = (int(s) for s in TtcStatus)


# ----------------------------------------------------------------------------- parameters


def _gain_array(name: str, value, dims: int | None) -> np.ndarray:
    a = np.array(value, dtype=float)
    if a.ndim == 0:
        if dims is None:
            raise ValueError(f"{name}: a scalar gain needs the number of axes")
        a = np.full(dims, float(a))
    if a.ndim not in (1, 2) or a.shape[-1] == 0:
        raise ValueError(f"{name} must have shape (D,) or (N, D), got {a.shape}")
    if dims is not None and a.shape[-1] != dims:
        raise ValueError(f"{name} has {a.shape[-1]} axes, expected {dims}")
    if not np.all(np.isfinite(a)) or np.any(a <= 0):
        bad = a[~(np.isfinite(a) & (a > 0))].ravel()[0]
        raise ValueError(f"{name} gains must be finite and > 0, got {bad!r}")
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class ProspectiveLaw:
    """Gains and options of the prospective law (validated here, the boundary).

    alpha, beta: (D,) or (N, D), 1/s, per axis: alpha scales the required
        velocity into an acceleration, beta damps the hand velocity; all finite and
        > 0. A scalar is broadcast to ``axes``' length.
    axes: (D,) bool, the axes the hand moves along (default: all).
    alpha_near, beta_near: gains after the switch (same shape rules), used when
        ``d_switch`` (m, scalar or (N,)) is set; default: alpha/beta (no change).
    ttc, closing, distance, on_undefined: see the module docstring.
    ttc_min: s, floor of a valid TTC (default None -> one step ``dt``).
    """

    alpha: np.ndarray
    beta: np.ndarray
    axes: np.ndarray | None = None  # None -> all axes; an array after __post_init__
    alpha_near: np.ndarray | None = None  # None -> alpha; an array after __post_init__
    beta_near: np.ndarray | None = None  # None -> beta; an array after __post_init__
    d_switch: float | np.ndarray | None = None
    ttc: TtcMode = "ttc1"
    closing: ClosingMode = "ball_speed"
    distance: DistanceMode = "full"
    on_undefined: UndefinedMode = "zero"
    ttc_min: float | None = None
    distance_mask: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        dims = None if self.axes is None else len(np.atleast_1d(self.axes))
        if dims is None:
            for v in (self.alpha, self.beta):
                if np.ndim(v) >= 1:
                    dims = np.shape(v)[-1]
                    break
        if dims is None:
            raise ValueError("give axes, or alpha/beta with one value per axis")
        axes = np.ones(dims, dtype=bool) if self.axes is None else np.asarray(self.axes)
        if axes.dtype != bool or axes.shape != (dims,) or not axes.any():
            raise ValueError(
                f"axes must be a (D,) bool mask with at least one True, got {self.axes!r}"
            )
        axes = axes.copy()
        axes.setflags(write=False)
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        set_("axes", axes)
        set_("alpha", _gain_array("alpha", self.alpha, dims))
        set_("beta", _gain_array("beta", self.beta, dims))
        set_(
            "alpha_near",
            self.alpha
            if self.alpha_near is None
            else _gain_array("alpha_near", self.alpha_near, dims),
        )
        set_(
            "beta_near",
            self.beta if self.beta_near is None else _gain_array("beta_near", self.beta_near, dims),
        )
        rows = {a.shape[0] for a in (self.alpha, self.beta, *self.near_gains) if a.ndim == 2}
        if len(rows) > 1:
            raise ValueError(f"batched gains disagree on N: {sorted(rows)}")
        if self.d_switch is not None:
            d = np.asarray(self.d_switch, dtype=float)
            if d.ndim > 1 or not np.all(np.isfinite(d)) or np.any(d < 0):
                raise ValueError(
                    f"d_switch must be a finite distance >= 0 (m), got {self.d_switch!r}"
                )
            if d.ndim == 1 and rows and d.shape[0] not in rows:
                raise ValueError(f"d_switch has {d.shape[0]} entries, gains have N = {rows}")
        for name, value, valid in (
            ("ttc", self.ttc, TTC_MODES),
            ("closing", self.closing, CLOSING_MODES),
            ("distance", self.distance, DISTANCE_MODES),
            ("on_undefined", self.on_undefined, UNDEFINED_MODES),
        ):
            if value not in valid:
                raise ValueError(f"unknown {name} {value!r}; valid: {', '.join(valid)}")
        if self.distance == "axis":
            mask = ~axes
            if not mask.any():
                raise ValueError(
                    "distance='axis' needs at least one axis the hand does not move along"
                )
        else:
            mask = np.ones(dims, dtype=bool)
        mask.setflags(write=False)
        set_("distance_mask", mask)
        if self.ttc_min is not None and not (np.isfinite(self.ttc_min) and self.ttc_min > 0):
            raise ValueError(f"ttc_min must be > 0 (s), got {self.ttc_min!r}")

    @property
    def axis_mask(self) -> np.ndarray:
        """(D,) bool, the axes the hand moves along."""
        assert self.axes is not None  # set by __post_init__
        return self.axes

    @property
    def near_gains(self) -> tuple[np.ndarray, np.ndarray]:
        """(alpha_near, beta_near) as arrays (the far gains when none were given)."""
        assert self.alpha_near is not None and self.beta_near is not None
        return self.alpha_near, self.beta_near

    @property
    def dims(self) -> int:
        return int(self.axis_mask.shape[0])

    @property
    def batch(self) -> int | None:
        """N when any gain is batched, else None (one gain set for every hand)."""
        for a in (self.alpha, self.beta, *self.near_gains):
            if a.ndim == 2:
                return int(a.shape[0])
        d = np.asarray(self.d_switch) if self.d_switch is not None else None
        return int(d.shape[0]) if d is not None and d.ndim == 1 else None

    @property
    def history_needed(self) -> int:
        """Past samples (before the current one) the TTC estimate needs."""
        return 2 if self.ttc == "ttc1" else 3


# ----------------------------------------------------------------------------- TTC


def _norm(v: np.ndarray) -> np.ndarray:
    # explicit sum of squares: bitwise identical whatever the batch composition
    return np.sqrt((v * v).sum(axis=-1))


def masked_distance(
    ball: np.ndarray, hand: np.ndarray, mask: np.ndarray | None = None
) -> np.ndarray:
    """Distance (m) between ``ball`` and ``hand`` ``(..., D)`` over the components in ``mask``."""
    diff = np.asarray(ball, dtype=float) - np.asarray(hand, dtype=float)
    if mask is not None:
        diff = np.where(mask, diff, 0.0)
    return _norm(diff)


def ttc1(
    ball_prev: np.ndarray,
    ball_prev2: np.ndarray,
    hand_prev: np.ndarray,
    dt: float,
    *,
    closing: ClosingMode = "ball_speed",
    hand_prev2: np.ndarray | None = None,
    mask: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """First-order time to contact (s), distance over closing speed: ``(ttc, status)``, ``(...,)``.

    ball_prev, ball_prev2: (..., D) ball positions (m, world) at t-1 and t-2.
    hand_prev: (..., D) hand position at t-1; hand_prev2 at t-2 (needed only for
        ``closing="range_rate"``). mask: (D,) bool, components in the distance.
    dt: s between the samples.
    ttc = d(t-1) / c with c the ball speed ||ball_prev - ball_prev2|| / dt, or the
    range rate (d(t-2) - d(t-1)) / dt. c <= CLOSING_EPS -> ttc = inf, NOT_CLOSING.
    """
    d1 = masked_distance(ball_prev, hand_prev, mask)
    if closing == "ball_speed":
        c = _norm(np.asarray(ball_prev, dtype=float) - np.asarray(ball_prev2, dtype=float)) / dt
    elif closing == "range_rate":
        if hand_prev2 is None:
            raise ValueError("closing='range_rate' needs hand_prev2")
        c = (masked_distance(ball_prev2, hand_prev2, mask) - d1) / dt
    else:
        raise ValueError(f"unknown closing {closing!r}; valid: {', '.join(CLOSING_MODES)}")
    ok = c > CLOSING_EPS
    ttc = np.where(ok, d1 / np.where(ok, c, 1.0), np.inf)
    status = np.where(ok, _VALID, _NOT_CLOSING).astype(np.int8)
    return ttc, status


def ttc2(x: np.ndarray, xdot: np.ndarray, xddot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Second-order time to contact (s), ``(ttc, status)``, elementwise over arrays.

    x: signed gap (m), negative before contact; xdot (m/s) its rate (> 0 when
    closing); xddot (m/s^2) its (assumed constant) acceleration. TTC solves
    x + xdot tau + xddot tau^2 / 2 = 0:

        tau = (-xdot + sqrt(xdot^2 - 2 xddot x)) / xddot = -2 x / (xdot + sqrt(xdot^2 - 2 xddot x))

    The second (algebraically equal) form is evaluated: it has no cancellation and
    its xddot -> 0 limit is -x/xdot. Negative discriminant (the gap stops closing
    before contact), a zero denominator (xddot = 0 and xdot <= 0) or a root
    tau < 0 -> ttc = inf, status NO_ROOT (NOT_CLOSING for xddot = 0, xdot <= 0).
    x = 0 with xdot > 0 gives tau = 0 (contact now).
    """
    x, xdot, xddot = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (x, xdot, xddot)))
    disc = xdot * xdot - 2.0 * xddot * x
    has_root = disc >= 0
    den = xdot + np.sqrt(np.where(has_root, disc, 0.0))
    den_ok = den > CLOSING_EPS
    tau = np.where(has_root & den_ok, -2.0 * x / np.where(den_ok, den, 1.0), np.inf)
    ok = has_root & den_ok & (tau >= 0)
    status = np.full(x.shape, _VALID, dtype=np.int8)
    status[~ok] = _NO_ROOT
    status[has_root & ~den_ok & (xddot == 0)] = _NOT_CLOSING
    return np.where(ok, tau, np.inf), status


def ttc2_from_distances(
    d1: np.ndarray, d2: np.ndarray, d3: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """TTC2 (s) from three past distances d(t-1), d(t-2), d(t-3) (m) at spacing ``dt``.

    Rate and acceleration at t-1 are the second-order backward differences
    (3 d1 - 4 d2 + d3) / (2 dt) and (d1 - 2 d2 + d3) / dt^2: exact for a gap with
    constant acceleration, so TTC2 is then exact.
    """
    rate = (3.0 * d1 - 4.0 * d2 + d3) / (2.0 * dt)
    acc = (d1 - 2.0 * d2 + d3) / (dt * dt)
    return ttc2(-d1, -rate, -acc)


# ----------------------------------------------------------------------------- the law


@dataclass(frozen=True)
class ProspectiveCommand:
    """One step of the law for N hands.

    acceleration, required_velocity: (N, D), m/s^2 and m/s (zero on inactive axes).
    ttc: (N,) s (inf when undefined); ttc_status: (N,) int8 :class:`TtcStatus`.
    switched: (N,) bool, the gain switch state after this step.
    """

    acceleration: np.ndarray
    required_velocity: np.ndarray
    ttc: np.ndarray
    ttc_status: np.ndarray
    switched: np.ndarray


def required_velocity(
    ball: np.ndarray,
    hand: np.ndarray,
    ttc: np.ndarray,
    valid: np.ndarray,
    previous: np.ndarray | None = None,
) -> np.ndarray:
    """v_req = (ball - hand) / ttc ``(N, D)`` m/s, per axis; where not ``valid`` 0 or ``previous``.

    ball, hand: (N, D) m; ttc: (N,) s (> 0 where valid); valid: (N,) bool;
    previous: (N, D) m/s, the value held when TTC is undefined (None -> 0).
    """
    safe = np.where(valid, ttc, 1.0)[..., None]
    v = (np.asarray(ball, dtype=float) - np.asarray(hand, dtype=float)) / safe
    fallback = 0.0 if previous is None else previous
    return np.where(valid[..., None], v, fallback)


def prospective_acceleration(
    required: np.ndarray, hand_velocity: np.ndarray, alpha: np.ndarray, beta: np.ndarray
) -> np.ndarray:
    """a = alpha v_req - beta v_e ``(N, D)`` m/s^2; gains (D,) or (N, D)."""
    return alpha * required - beta * hand_velocity


def prospective_command(
    law: ProspectiveLaw,
    ball_history: np.ndarray,
    hand_history: np.ndarray,
    hand_velocity: np.ndarray,
    dt: float,
    *,
    previous_required: np.ndarray | None = None,
    switched: np.ndarray | None = None,
    ttc_known: np.ndarray | None = None,
) -> ProspectiveCommand:
    """The law at one control step (pure): what the free point and the arm both call.

    ball_history: (H, N, D) or (H, D) ball positions (m, world), newest first:
        index 0 is now (t), 1 is t-1, ... ; H - 1 past samples are available.
    hand_history: (H', N, D) hand positions, newest first, H' >= min(H, history
        needed + 1); index 0 is the hand now.
    hand_velocity: (N, D) m/s now. dt: s between history samples (the control period).
    previous_required: (N, D) m/s, held when TTC is undefined and on_undefined="hold".
    switched: (N,) bool, gain switch state before this step (None -> False).
    ttc_known: (N,) s, a TTC known from elsewhere (e.g. a trajectory predictor)
        used instead of the estimate; entries that are not finite and > 0 are
        undefined (NOT_CLOSING). ``ttc_min`` still applies.
    With fewer than ``law.history_needed`` past samples TTC is NO_HISTORY.
    """
    hand_history = np.asarray(hand_history, dtype=float)
    hand = hand_history[0]
    n = hand.shape[0]
    ball_history = np.asarray(ball_history, dtype=float)
    if ball_history.ndim == 2:
        ball_history = np.broadcast_to(
            ball_history[:, None, :], (ball_history.shape[0],) + hand.shape
        )
    ball = ball_history[0]
    mask = law.distance_mask
    past = ball_history.shape[0] - 1
    if ttc_known is not None:
        ttc_known = np.broadcast_to(np.asarray(ttc_known, dtype=float), (n,))
        ok = np.isfinite(ttc_known) & (ttc_known > 0)
        ttc = np.where(ok, ttc_known, np.inf)
        status = np.where(ok, _VALID, _NOT_CLOSING).astype(np.int8)
    elif past < law.history_needed:
        ttc = np.full(n, np.inf)
        status = np.full(n, _NO_HISTORY, dtype=np.int8)
    elif law.ttc == "ttc1":
        ttc, status = ttc1(
            ball_history[1],
            ball_history[2],
            hand_history[1],
            dt,
            closing=law.closing,
            hand_prev2=hand_history[2] if law.closing == "range_rate" else None,
            mask=mask,
        )
    else:
        d = [masked_distance(ball_history[i], hand_history[i], mask) for i in (1, 2, 3)]
        ttc, status = ttc2_from_distances(d[0], d[1], d[2], dt)
    valid = status == _VALID
    ttc_min = dt if law.ttc_min is None else law.ttc_min
    ttc = np.where(valid, np.maximum(ttc, ttc_min), ttc)

    switched = np.zeros(n, dtype=bool) if switched is None else np.asarray(switched, dtype=bool)
    if law.d_switch is not None:
        switched = switched | (masked_distance(ball, hand) < law.d_switch)
        sw = switched[:, None]
        alpha_near, beta_near = law.near_gains
        alpha = np.where(sw, alpha_near, law.alpha)
        beta = np.where(sw, beta_near, law.beta)
    else:
        alpha, beta = law.alpha, law.beta

    held = previous_required if law.on_undefined == "hold" else None
    req = required_velocity(ball, hand, ttc, valid, held)
    axes = law.axis_mask
    req = np.where(axes, req, 0.0)
    acc = np.where(axes, prospective_acceleration(req, hand_velocity, alpha, beta), 0.0)
    return ProspectiveCommand(acc, req, ttc, status, switched)


# ------------------------------------------------------------------------ free-point simulation


@dataclass(frozen=True)
class FreePointSeries:
    """Time series of a free-point run, sampled every step (index k, t_k = k dt).

    position, velocity: (K+1, N, D) hand (m, m/s). acceleration, required_velocity:
    (K+1, N, D), the command computed at step k (the last row repeats the
    command at K). ttc: (K+1, N) s (inf: undefined); ttc_status (K+1, N) int8;
    distance: (K+1, N) m, full hand-ball distance at t_k; switched: (K+1, N) bool.
    """

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    required_velocity: np.ndarray
    ttc: np.ndarray
    ttc_status: np.ndarray
    distance: np.ndarray
    switched: np.ndarray


@dataclass(frozen=True)
class FreePointResult:
    """Outcome of :func:`simulate_free_point` for N hands.

    caught: (N,) bool. catch_time: (N,) s (inf when not caught). catch_step: (N,)
    int, the step k at whose end (segment k -> k+1; or sample k for the "sample"
    rule) the catch happened, -1 if never. min_distance: (N,) m and
    min_distance_time (N,) s, the closest approach up to and including the catch
    (over the whole run when not caught). switch_step: (N,) int, the first step
    using the near gains, -1 if never. steps: steps simulated (K). dt: s.
    catch_rule: "segment" (exact closest approach on each 1-step segment of the
    relative motion, linear within a step) or "sample" (distances at t_k only).
    series: the time series when recorded, else None.
    """

    caught: np.ndarray
    catch_time: np.ndarray
    catch_step: np.ndarray
    min_distance: np.ndarray
    min_distance_time: np.ndarray
    switch_step: np.ndarray
    steps: int
    dt: float
    capture_radius: float
    catch_rule: str
    series: FreePointSeries | None = None


def _segment_approach(
    r0: np.ndarray, r1: np.ndarray, radius: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Closest approach of the relative position moving linearly from r0 to r1 (N, D).

    Returns (d_min (N,), s_min (N,) in [0, 1], entered (N,) bool, s_enter (N,)): the
    minimum distance, where it occurs, whether the distance gets <= radius on the
    segment and the first such fraction.
    """
    delta = r1 - r0
    a = (delta * delta).sum(axis=-1)
    b = 2.0 * (r0 * delta).sum(axis=-1)
    c = (r0 * r0).sum(axis=-1)
    moving = a > 0
    s_min = np.where(
        moving, np.minimum(np.maximum(-b / (2.0 * np.where(moving, a, 1.0)), 0.0), 1.0), 0.0
    )
    p = r0 + s_min[:, None] * delta
    d_min = _norm(p)
    entered = d_min <= radius
    cr = c - radius * radius
    disc = np.maximum(b * b - 4.0 * a * cr, 0.0)
    s_enter = np.where(
        cr <= 0, 0.0, np.where(moving, (-b - np.sqrt(disc)) / (2.0 * np.where(moving, a, 1.0)), 0.0)
    )
    s_enter = np.minimum(np.maximum(s_enter, 0.0), s_min)
    return d_min, s_min, entered, s_enter


def simulate_free_point(
    law: ProspectiveLaw,
    ball_positions: np.ndarray,
    dt: float = 1e-3,
    *,
    hand_start: np.ndarray | None = None,
    n: int | None = None,
    capture_radius: float = 0.01,
    catch_rule: CatchRule = "segment",
    record: bool = False,
    stop_when_caught: bool = True,
    ttc_known: np.ndarray | None = None,
) -> FreePointResult:
    """Run the law on N free-point hands against a sampled ball trajectory (Euler, step ``dt``).

    ball_positions: (K+1, D) (one ball for all hands) or (K+1, N, D), m, world,
        at t_k = k dt. hand_start: (D,) or (N, D) m (default origin); hands start at rest.
    n: number of hands when neither the gains nor the ball nor hand_start say it.
    capture_radius: m; caught when the hand-ball distance is <= it.
    record: keep the full time series (memory K*N*D*8 bytes per field).
    stop_when_caught: stop stepping once every hand has caught (the series then
        end at the last catch); outcomes do not depend on it.
    ttc_known: (K+1,) or (K+1, N) s, TTC supplied per step instead of the
        estimate (see :func:`prospective_command`); None: estimated.
    """
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be > 0 (s), got {dt!r}")
    if not (np.isfinite(capture_radius) and capture_radius > 0):
        raise ValueError(f"capture radius must be > 0 (m), got {capture_radius!r}")
    if catch_rule not in CATCH_RULES:
        raise ValueError(f"unknown catch rule {catch_rule!r}; valid: {', '.join(CATCH_RULES)}")
    balls = np.asarray(ball_positions, dtype=float)
    dims = law.dims
    if balls.ndim not in (2, 3) or balls.shape[-1] != dims or balls.shape[0] < 1:
        raise ValueError(
            f"ball positions must be (K+1, {dims}) or (K+1, N, {dims}), got {balls.shape}"
        )
    if not np.all(np.isfinite(balls)):
        raise ValueError("ball positions must be finite")
    sizes = {
        s for s in (law.batch, balls.shape[1] if balls.ndim == 3 else None, n) if s is not None
    }
    start = np.zeros(dims) if hand_start is None else np.asarray(hand_start, dtype=float)
    if start.ndim == 2:
        sizes.add(start.shape[0])
    if start.shape[-1] != dims or start.ndim > 2 or not np.all(np.isfinite(start)):
        raise ValueError(
            f"hand_start must be finite (D,) or (N, D) with D = {dims}, got {start.shape}"
        )
    if len(sizes) > 1:
        raise ValueError(f"batch sizes disagree: {sorted(sizes)}")
    n_hands = sizes.pop() if sizes else 1
    if balls.ndim == 2:
        balls = np.broadcast_to(balls[:, None, :], (balls.shape[0], n_hands, dims))
    steps = balls.shape[0] - 1
    if ttc_known is not None:
        ttc_known = np.asarray(ttc_known, dtype=float)
        if (
            ttc_known.shape[0] != steps + 1
            or ttc_known.ndim not in (1, 2)
            or (ttc_known.ndim == 2 and ttc_known.shape[1] != n_hands)
        ):
            raise ValueError(
                f"ttc_known must be ({steps + 1},) or ({steps + 1}, {n_hands}), "
                f"got {ttc_known.shape}"
            )

    pos = np.broadcast_to(start, (n_hands, dims)).copy()
    vel = np.zeros((n_hands, dims))
    req_prev = np.zeros((n_hands, dims))
    switched = np.zeros(n_hands, dtype=bool)
    hist_len = law.history_needed + 1
    hand_hist = [pos.copy()]  # newest first, at most hist_len entries

    r0 = balls[0] - pos
    d0 = _norm(r0)
    caught = d0 <= capture_radius
    catch_step = np.where(caught, 0, -1)
    catch_time = np.where(caught, 0.0, np.inf)
    min_d = d0.copy()
    min_t = np.zeros(n_hands)
    switch_step = np.full(n_hands, -1)

    if record:
        shape = (steps + 1, n_hands, dims)
        s_pos, s_vel, s_acc, s_req = (np.zeros(shape) for _ in range(4))
        s_ttc = np.full((steps + 1, n_hands), np.inf)
        s_stat = np.zeros((steps + 1, n_hands), dtype=np.int8)
        s_dist = np.zeros((steps + 1, n_hands))
        s_sw = np.zeros((steps + 1, n_hands), dtype=bool)
        s_pos[0], s_dist[0] = pos, d0

    last = 0
    cmd = None
    for k in range(steps):
        lo = max(0, k - law.history_needed)
        ball_hist = balls[lo : k + 1][::-1]
        cmd = prospective_command(
            law,
            ball_hist,
            np.stack(hand_hist),
            vel,
            dt,
            previous_required=req_prev,
            switched=switched,
            ttc_known=None if ttc_known is None else ttc_known[k],
        )
        newly = cmd.switched & ~switched
        switch_step[newly] = k
        switched = cmd.switched
        req_prev = cmd.required_velocity
        if record:
            s_acc[k], s_req[k], s_ttc[k], s_stat[k], s_sw[k] = (
                cmd.acceleration,
                cmd.required_velocity,
                cmd.ttc,
                cmd.ttc_status,
                cmd.switched,
            )
        pos = pos + dt * vel
        vel = vel + dt * cmd.acceleration
        hand_hist.insert(0, pos)
        del hand_hist[hist_len:]

        r1 = balls[k + 1] - pos
        active = ~caught
        if catch_rule == "segment":
            d_seg, s_seg, entered, s_in = _segment_approach(r0, r1, capture_radius)
            better = active & (d_seg < min_d)
            min_d = np.where(better, d_seg, min_d)
            min_t = np.where(better, (k + s_seg) * dt, min_t)
            new = active & entered
            catch_time = np.where(new, (k + s_in) * dt, catch_time)
            catch_step = np.where(new, k, catch_step)
        else:
            d1 = _norm(r1)
            better = active & (d1 < min_d)
            min_d = np.where(better, d1, min_d)
            min_t = np.where(better, (k + 1) * dt, min_t)
            new = active & (d1 <= capture_radius)
            catch_time = np.where(new, (k + 1) * dt, catch_time)
            catch_step = np.where(new, k + 1, catch_step)
        caught = caught | new
        r0 = r1
        last = k + 1
        if record:
            s_pos[k + 1], s_vel[k + 1], s_dist[k + 1] = pos, vel, _norm(r1)
        if stop_when_caught and caught.all():
            break

    series = None
    if record:
        if cmd is not None:  # the last row repeats the last command
            s_acc[last], s_req[last], s_ttc[last], s_stat[last], s_sw[last] = (
                cmd.acceleration,
                cmd.required_velocity,
                cmd.ttc,
                cmd.ttc_status,
                cmd.switched,
            )
        cut = slice(0, last + 1)
        series = FreePointSeries(
            s_pos[cut],
            s_vel[cut],
            s_acc[cut],
            s_req[cut],
            s_ttc[cut],
            s_stat[cut],
            s_dist[cut],
            s_sw[cut],
        )
    return FreePointResult(
        caught,
        catch_time,
        catch_step,
        min_d,
        min_t,
        switch_step,
        last,
        dt,
        float(capture_radius),
        catch_rule,
        series,
    )
