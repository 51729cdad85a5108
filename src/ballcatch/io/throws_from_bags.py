"""Split a recorded ball-point stream into throws, rejecting outliers (pure NumPy).

Real recordings (shared/data/README.md) hold several throws per bag, a ball at
rest (or a static false detection) between them, samples metres away (often
the first of a throw), irregular spacing and gaps. The model of one throw is a
free quadratic per axis, p(t) = p0 + v0·(t − t0) + ½·a·(t − t0)², so nothing is
assumed about the axes (some recordings have gravity along +z, i.e. z down).

Segmentation is sequential RANSAC:

1. Hypotheses: exact quadratics through sample triples (i, i+k, i+2k) of the
   samples not yet assigned (all spacings k with the triple spanning at most
   ``hypothesis_span_s``; evenly subsampled to ``max_hypotheses``), kept when
   physically plausible (``|a| <= max_accel``, speed ``<= max_speed`` over the
   triple). Pieces of the stream separated by gaps above ``max_gap_s`` are
   segmented independently (no segment can span such a gap).
2. A sample is an inlier when its 3-D residual is below ``gate_m``. A segment
   is a run of inliers without a time gap above ``max_gap_s`` and without more
   than ``max_misses`` rejected samples in a row.
3. The best hypotheses (most inliers) are refined by least squares on their
   run and re-gated until the run is stable; the largest run wins, becomes a
   segment, and every unassigned sample inside its time span is removed (the
   rejected ones are its outliers). Repeat while a run of ``min_samples`` exists.
4. A segment whose fitted travel is below ``min_travel_m`` is STATIC (a ball at
   rest or a fixed false detection). A moving segment is a THROW when it is free
   fall: its ``ballistic_rms`` (below) is at most ``max_ballistic_rms``;
   otherwise it is OTHER (a ball carried, rolling or bouncing; tracking junk).

Per segment, ``ballistic_rms`` refits with the acceleration fixed to ``g``
along a signed axis (only p0, v0 free); the gravity axis and sign are those of
the best of the six such fits. (The free fit's acceleration is reported too;
on short real throws its largest component is not always the gravity axis.)
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

G = 9.81  # m/s^2


@dataclass(frozen=True)
class SegmentationParams:
    """Thresholds of :func:`segment_stream` (m, s, m/s, m/s²). Defaults: see docs/ros.md."""

    gate_m: float = 0.15
    max_gap_s: float = 0.3
    max_misses: int = 3
    min_samples: int = 8
    min_travel_m: float = 0.3
    max_ballistic_rms: float = 0.10
    max_speed: float = 25.0
    max_accel: float = 40.0
    hypothesis_span_s: float = 1.0
    max_hypotheses: int = 5000
    refine_candidates: int = 12

    def __post_init__(self) -> None:
        for name in ("gate_m", "max_gap_s", "min_travel_m", "max_ballistic_rms", "max_speed",
                     "max_accel", "hypothesis_span_s"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise ValueError(f"SegmentationParams.{name} must be a positive number, got {v!r}")
        for name, lo in (("max_misses", 0), ("min_samples", 3), ("refine_candidates", 1),
                         ("max_hypotheses", 1)):
            v = getattr(self, name)
            if not isinstance(v, (int, np.integer)) or v < lo:
                raise ValueError(f"SegmentationParams.{name} must be an integer >= {lo}, got {v!r}")


class SegmentKind(enum.Enum):
    THROW = "throw"  # moving, free fall with |a| = g along one axis
    STATIC = "static"  # travel below min_travel_m
    OTHER = "other"  # moving, not free fall


@dataclass(frozen=True)
class Segment:
    """One segment of a stream.

    ``indices`` ``(M,)``: kept samples (indices into the input arrays, time order);
    ``rejected`` ``(K,)``: samples inside the segment's time span that failed the
    gate. ``coeffs`` ``(3, 3)``: rows p0 (m), v0 (m/s), a (m/s²) of the fit at
    ``t0`` (s, the first kept sample), in the stream's frame. ``rms`` (m): RMS of
    the kept samples' 3-D residuals.
    """

    kind: SegmentKind
    indices: np.ndarray
    rejected: np.ndarray
    t0: float
    t_end: float
    coeffs: np.ndarray
    rms: float
    ballistic_rms: float
    gravity_axis: int
    gravity_sign: int

    @property
    def n_samples(self) -> int:
        return int(self.indices.shape[0])

    @property
    def acceleration(self) -> np.ndarray:
        """Fitted acceleration ``(3,)``, m/s², stream frame."""
        return self.coeffs[2]

    def position(self, t: np.ndarray) -> np.ndarray:
        """Fitted position ``(..., 3)`` (m) at times ``t`` ``(...,)`` (s)."""
        return _evaluate(self.coeffs, np.asarray(t, dtype=float) - self.t0)


@dataclass(frozen=True)
class Segmentation:
    """All segments of a stream of ``n_samples`` samples; ``outliers`` ``(K,)``: the
    indices of samples in no segment (rejected inside spans and stray ones)."""

    n_samples: int
    segments: tuple[Segment, ...]
    outliers: np.ndarray
    params: SegmentationParams = field(default_factory=SegmentationParams)

    @property
    def throws(self) -> tuple[Segment, ...]:
        return tuple(s for s in self.segments if s.kind is SegmentKind.THROW)

    @property
    def static(self) -> tuple[Segment, ...]:
        return tuple(s for s in self.segments if s.kind is SegmentKind.STATIC)

    @property
    def other(self) -> tuple[Segment, ...]:
        return tuple(s for s in self.segments if s.kind is SegmentKind.OTHER)


#: Largest |coordinate| (m) a sample may have: beyond it the sample is an outlier.
MAX_COORD_M = 1e9


def _design(dt: np.ndarray) -> np.ndarray:
    return np.stack((np.ones_like(dt), dt, 0.5 * dt**2), axis=-1)


def _evaluate(coeffs: np.ndarray, dt: np.ndarray) -> np.ndarray:
    return _design(dt) @ coeffs


def _fit(dt: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Least-squares (3, 3) coefficients of p (M, 3) over dt (M,)."""
    return np.linalg.lstsq(_design(dt), p, rcond=None)[0]


def _runs(inlier: np.ndarray, t: np.ndarray, params: SegmentationParams) -> list[np.ndarray]:
    """Positions (into ``inlier``) of each run of inliers, split at long gaps or miss streaks."""
    idx = np.flatnonzero(inlier)
    if idx.size == 0:
        return []
    breaks = (np.diff(t[idx]) > params.max_gap_s) | (np.diff(idx) - 1 > params.max_misses)
    return np.split(idx, np.flatnonzero(breaks) + 1)


def _hypotheses(t: np.ndarray, p: np.ndarray, params: SegmentationParams) -> np.ndarray:
    """Coefficients (H, 3, 3) at t=0 of plausible quadratics through triples (i, i+k, i+2k)
    spanning at most ``hypothesis_span_s``."""
    n = t.shape[0]
    blocks = []
    for k in range(1, (n - 1) // 2 + 1):
        i = np.arange(n - 2 * k)
        i = i[t[i + 2 * k] - t[i] <= params.hypothesis_span_s]
        if i.size == 0:
            if np.all(t[2 * k :] - t[: n - 2 * k] > params.hypothesis_span_s):
                break  # wider spacings only span more
            continue
        blocks.append(np.stack((i, i + k, i + 2 * k), axis=1))
    if not blocks:
        return np.zeros((0, 3, 3))
    tri = np.concatenate(blocks)
    if tri.shape[0] > params.max_hypotheses:  # long gap-free pieces: an even subsample
        tri = tri[np.linspace(0, tri.shape[0] - 1, params.max_hypotheses).astype(int)]
    ta, tb, tc = t[tri[:, 0]], t[tri[:, 1]], t[tri[:, 2]]
    pa, pb, pc = p[tri[:, 0]], p[tri[:, 1]], p[tri[:, 2]]
    ok = (tb - ta > 1e-6) & (tc - tb > 1e-6)
    ta, tb, tc, pa, pb, pc = ta[ok], tb[ok], tc[ok], pa[ok], pb[ok], pc[ok]
    d1 = (pb - pa) / (tb - ta)[:, None]  # divided differences
    d2 = ((pc - pb) / (tc - tb)[:, None] - d1) / (tc - ta)[:, None]
    acc = 2.0 * d2
    # Newton form p(t) = pa + d1 (t - ta) + d2 (t - ta)(t - tb), expanded at t = 0
    v0 = d1 - d2 * (ta + tb)[:, None]
    p0 = pa - d1 * ta[:, None] + d2 * (ta * tb)[:, None]
    v_a, v_c = v0 + acc * ta[:, None], v0 + acc * tc[:, None]
    plausible = (
        (np.linalg.norm(acc, axis=1) <= params.max_accel)
        & (np.linalg.norm(v_a, axis=1) <= params.max_speed)
        & (np.linalg.norm(v_c, axis=1) <= params.max_speed)
    )
    return np.stack((p0, v0, acc), axis=1)[plausible]


def _grow(run: np.ndarray, t: np.ndarray, p: np.ndarray, params: SegmentationParams):
    """Refine a run by least squares + re-gating until stable; (run, coeffs at t=0) or None."""
    coeffs = None
    for _ in range(10):
        if run.size < 3:
            return None
        tc = t[run].mean()
        c = _fit(t[run] - tc, p[run])
        # back to t = 0 reference: p(t) = c0 + c1 (t - tc) + c2/2 (t - tc)^2
        coeffs = np.stack((c[0] - c[1] * tc + 0.5 * c[2] * tc**2, c[1] - c[2] * tc, c[2]))
        resid = np.linalg.norm(p - _evaluate(coeffs, t), axis=1)
        runs = _runs(resid < params.gate_m, t, params)
        if not runs:
            return None
        overlap = [np.intersect1d(r, run).size for r in runs]
        new = runs[int(np.argmax(overlap))]
        if np.array_equal(new, run):
            break
        run = new
    return run, coeffs


def _best_segment(t: np.ndarray, p: np.ndarray, params: SegmentationParams):
    hyps = _hypotheses(t, p, params)
    if hyps.shape[0] == 0:
        return None
    design = _design(t)
    n = t.shape[0]
    block = max(1, 2_000_000 // max(1, n))  # bound the (N, B, 3) temporaries
    counts = np.empty(hyps.shape[0], dtype=int)
    for b in range(0, hyps.shape[0], block):
        h = hyps[b : b + block]
        # one GEMM: (N, 3) @ (3, B*3) -> predictions (N, B, 3)
        pred = (design @ h.transpose(1, 0, 2).reshape(3, -1)).reshape(n, -1, 3)
        d2 = np.sum((pred - p[:, None, :]) ** 2, axis=2)
        counts[b : b + block] = np.count_nonzero(d2 < params.gate_m**2, axis=0)
    order = np.argsort(-counts, kind="stable")
    best = None
    seen: set[bytes] = set()
    for h in order[: params.refine_candidates]:
        inlier = np.linalg.norm(design @ hyps[h] - p, axis=1) < params.gate_m
        for run in _runs(inlier, t, params):
            if run.size < params.min_samples or run.tobytes() in seen:
                continue
            seen.add(run.tobytes())
            grown = _grow(run, t, p, params)
            if grown is None:
                continue
            r, c = grown
            if r.size < params.min_samples or np.linalg.norm(c[2]) > params.max_accel:
                continue
            rms = float(np.sqrt(np.mean(np.sum((p[r] - _evaluate(c, t[r])) ** 2, axis=1))))
            key = (r.size, -rms)
            if best is None or key > best[0]:
                best = (key, r, c)
    return None if best is None else (best[1], best[2])


def _ballistic_rms(dt: np.ndarray, p: np.ndarray, acc: np.ndarray) -> float:
    """RMS (m) of the best fit with acceleration fixed to ``acc`` (3,) (p0, v0 free)."""
    q = p - 0.5 * dt[:, None] ** 2 * acc
    A = _design(dt)[:, :2]
    c = np.linalg.lstsq(A, q, rcond=None)[0]
    r = q - A @ c
    return float(np.sqrt(np.mean(np.sum(r**2, axis=1))))


def segment_stream(t: np.ndarray, positions: np.ndarray,
                   params: SegmentationParams | None = None) -> Segmentation:
    """Segments of a ball-point stream: ``t`` ``(N,)`` s, ``positions`` ``(N, 3)`` m (any frame).

    Samples need not be sorted; non-finite samples, and samples with a coordinate beyond
    :data:`MAX_COORD_M` (a corrupted value: no tracking frame is that large, and its square
    would overflow), are outliers. Indices in the result refer to the input arrays.
    """
    params = params or SegmentationParams()
    t = np.asarray(t, dtype=float)
    positions = np.asarray(positions, dtype=float)
    if t.ndim != 1 or positions.shape != (t.shape[0], 3):
        raise ValueError(f"need t (N,) and positions (N, 3), got {t.shape} and {positions.shape}")
    finite = np.isfinite(t) & np.all(np.abs(positions) <= MAX_COORD_M, axis=1)  # NaN: False
    order = np.flatnonzero(finite)[np.argsort(t[finite], kind="stable")]
    # no segment spans a gap above max_gap_s: the pieces between such gaps are independent
    pieces = np.split(order, np.flatnonzero(np.diff(t[order]) > params.max_gap_s) + 1)
    segments: list[Segment] = []
    for piece in pieces:
        segments.extend(_segment_piece(t, positions, piece, params))
    segments.sort(key=lambda s: s.t0)
    assigned = np.concatenate([s.indices for s in segments]) if segments else np.zeros(0, int)
    outliers = np.setdiff1d(np.arange(t.shape[0]), assigned)
    return Segmentation(n_samples=int(t.shape[0]), segments=tuple(segments),
                        outliers=outliers, params=params)


def _segment_piece(t: np.ndarray, positions: np.ndarray, remaining: np.ndarray,
                   params: SegmentationParams) -> list[Segment]:
    """Sequential RANSAC over the samples ``remaining`` (indices, time order)."""
    segments: list[Segment] = []
    while remaining.size >= params.min_samples:
        t_rem, p_rem = t[remaining], positions[remaining]
        origin = t_rem[0]  # conditioning: fit in time since the first remaining sample
        found = _best_segment(t_rem - origin, p_rem, params)
        if found is None:
            break
        run, c = found
        lo, hi = run[0], run[-1]
        kept = remaining[run]
        rejected = np.setdiff1d(remaining[lo : hi + 1], kept)
        t0 = float(t[kept[0]])
        s = t0 - origin  # re-reference the coefficients to t0
        coeffs = np.stack((c[0] + c[1] * s + 0.5 * c[2] * s**2, c[1] + c[2] * s, c[2]))
        dt = t[kept] - t0
        resid = positions[kept] - _evaluate(coeffs, dt)
        rms = float(np.sqrt(np.mean(np.sum(resid**2, axis=1))))
        travel = float(np.linalg.norm(_evaluate(coeffs, np.array([dt[-1]]))[0] - coeffs[0]))
        # gravity: the signed axis whose fixed-g fit is best (6 candidates)
        candidates = [(_ballistic_rms(dt, positions[kept], sgn * G * np.eye(3)[ax]), ax, sgn)
                      for ax in range(3) for sgn in (-1, 1)]
        ballistic, axis, sign = min(candidates)
        if travel < params.min_travel_m:
            kind = SegmentKind.STATIC
        elif ballistic <= params.max_ballistic_rms:
            kind = SegmentKind.THROW
        else:
            kind = SegmentKind.OTHER
        segments.append(Segment(
            kind=kind, indices=kept, rejected=rejected, t0=t0, t_end=float(t[kept[-1]]),
            coeffs=coeffs, rms=rms, ballistic_rms=ballistic, gravity_axis=axis, gravity_sign=sign,
        ))
        remaining = np.concatenate((remaining[:lo], remaining[hi + 1 :]))
    return segments


@dataclass(frozen=True)
class ThrowSummary:
    """Numbers of one throw for reports (s, m, m/s²)."""

    t_start: float
    duration: float
    n_samples: int
    n_rejected: int
    rms: float
    ballistic_rms: float
    acceleration: tuple[float, float, float]
    gravity_axis: str
    gravity_sign: int


@dataclass(frozen=True)
class BagThrowReport:
    """Per-bag summary: samples read, throws found, static and other segments, outliers."""

    bag: str
    topic: str
    n_samples: int
    n_static_segments: int
    n_static_samples: int
    n_other_segments: int
    n_other_samples: int
    n_outliers: int
    throws: tuple[ThrowSummary, ...]

    @property
    def n_throws(self) -> int:
        return len(self.throws)


def summarize(seg: Segmentation, bag: str = "", topic: str = "") -> BagThrowReport:
    """A :class:`BagThrowReport` of a segmentation (times relative to the first throw's t0)."""
    throws = seg.throws
    start = throws[0].t0 if throws else 0.0
    return BagThrowReport(
        bag=bag, topic=topic, n_samples=seg.n_samples,
        n_static_segments=len(seg.static),
        n_static_samples=int(sum(s.n_samples for s in seg.static)),
        n_other_segments=len(seg.other),
        n_other_samples=int(sum(s.n_samples for s in seg.other)),
        n_outliers=int(seg.outliers.shape[0]),
        throws=tuple(
            ThrowSummary(
                t_start=s.t0 - start, duration=s.t_end - s.t0, n_samples=s.n_samples,
                n_rejected=int(s.rejected.shape[0]), rms=s.rms, ballistic_rms=s.ballistic_rms,
                acceleration=tuple(float(a) for a in s.acceleration),
                gravity_axis="xyz"[s.gravity_axis], gravity_sign=s.gravity_sign,
            )
            for s in throws
        ),
    )


def throws_in_bag(path: str | Path, topic: str | None = None,
                  params: SegmentationParams | None = None) -> tuple[Segmentation, BagThrowReport]:
    """Read the ball points of a bag (:func:`ballcatch.io.bags.read_points`) and segment them."""
    from ballcatch.io.bags import read_points

    stream = read_points(path, topic)
    seg = segment_stream(stream.t, stream.positions, params)
    return seg, summarize(seg, bag=Path(path).name, topic=stream.topic)
