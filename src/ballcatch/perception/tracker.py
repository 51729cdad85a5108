"""A ball tracker over a frame sequence: colour + background motion + streak model +
a predicted search region, candidates ranked by :mod:`ballcatch.perception.scoring`.

Per frame (``detect`` is called in time order; ``time`` in s):

1. candidate mask = HSV mask OR the streak mixing mask (:mod:`motion`; inside the
   search region once a track exists, the whole frame otherwise), then closing
   and opening; blobs of at least ``min_area`` px;
2. each blob -> the ball's centre and radius (:mod:`ball_geometry`: circle fit
   for a round blob, centroid of a streak), flags, the five score terms; a blob whose
   fitted centre lies more than ``max_outside_px`` outside the image (a ball mostly out
   of view, its centre extrapolated from a short arc) is not a candidate;
3. the best candidate with score >= ``min_score`` extends the track; range from
   the apparent size (``D = R sqrt(1 + (f/r)^2)``) gives the 3-D point when there
   is no depth;
4. the prediction for the next frame: a ``predictor(time) -> (u, v, sigma_px)``
   given by the caller (e.g. the estimator's predicted path projected into the
   image), else a constant-acceleration fit (least squares, quadratic in time)
   over the last ``history`` track points (constant velocity with 2, constant
   position with 1), once the track holds ``confirm`` points (before that the size
   and track terms are neutral); the gate ``sigma = gate_px (1 + missed)``, the search region
   the prediction +- ``search_sigmas`` sigma + 2 radii; the track is dropped after
   ``max_missed`` frames without a detection.

The background is learned from every frame (:class:`motion.Background`).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ballcatch.perception.ball_geometry import (
    GeometryParams,
    ball_shape,
    point_from_pixel,
    range_from_radius,
)
from ballcatch.perception.camera import Camera
from ballcatch.perception.color import clean_mask, find_blobs, hsv_mask
from ballcatch.perception.detection import BALL_RADIUS, Detection, check_frame
from ballcatch.perception.hsv import HSV_PRESETS, HSVRange
from ballcatch.perception.motion import Background, MotionParams, hsv_to_bgr
from ballcatch.perception.scoring import ScoreParams

Predictor = Callable[[float], "tuple[float, float, float] | None"]


def reference_colour(hsv: HSVRange) -> tuple[int, int, int]:
    """A ball colour (OpenCV HSV) inside a range when none was measured: the hue centre
    (across the wrap for red), S and V a quarter of the way up their ranges."""
    if hsv.h_lo <= hsv.h_hi:
        h = (hsv.h_lo + hsv.h_hi) / 2
    else:
        h = ((hsv.h_lo + hsv.h_hi + 180) / 2) % 180
    return (int(round(h)), int(round(hsv.s_lo + 0.25 * (hsv.s_hi - hsv.s_lo))),
            int(round(hsv.v_lo + 0.25 * (hsv.v_hi - hsv.v_lo))))


@dataclass(frozen=True)
class TrackerDetector:
    """Parameters of the tracker (a stateful :class:`Detector`: call :meth:`start` to get a
    fresh :class:`Tracker`; ``detect`` on this object uses one internal tracker)."""

    hsv: HSVRange = field(default_factory=lambda: HSV_PRESETS["blue"])
    ref_hsv: tuple[int, int, int] | None = None
    close_size: int = 5
    open_size: int = 5
    min_area: float = 30.0
    ball_radius: float = BALL_RADIUS
    exposure: float = 0.0
    gate_px: float = 40.0
    search_sigmas: float = 4.0
    max_missed: int = 5
    history: int = 6
    confirm: int = 2
    max_candidates: int = 8
    max_outside_px: float = 0.0
    score: ScoreParams = field(default_factory=ScoreParams)
    geometry: GeometryParams = field(default_factory=GeometryParams)
    motion: MotionParams = field(default_factory=MotionParams)
    name: str = "track"

    def __post_init__(self) -> None:
        if not (self.ball_radius > 0 and math.isfinite(self.ball_radius) and self.ball_radius < 10):
            raise ValueError(f"ball radius must be in (0, 10) m, got {self.ball_radius!r}")
        if not (math.isfinite(self.exposure) and 0 <= self.exposure <= 1):
            raise ValueError(f"exposure must be in [0, 1] s, got {self.exposure!r}")
        if not (math.isfinite(self.gate_px) and 0 < self.gate_px < 1e5):
            raise ValueError(f"gate must be in (0, 1e5) px, got {self.gate_px!r}")
        if not (math.isfinite(self.max_outside_px) and self.max_outside_px >= 0):
            raise ValueError(f"max_outside_px must be >= 0 px, got {self.max_outside_px!r}")
        if not (0 <= self.min_area < 1e8):
            raise ValueError(f"min_area must be in [0, 1e8) px, got {self.min_area!r}")
        if self.max_missed < 0 or self.history < 1 or not 1 <= self.confirm <= self.history:
            raise ValueError("need max_missed >= 0, history >= 1, 1 <= confirm <= history")

    def start(self, predictor: Predictor | None = None) -> Tracker:
        return Tracker(self, predictor)

    def detect(self, bgr, depth_m, camera, time: float | None = None) -> list[Detection]:
        tracker = self.__dict__.get("_tracker")
        if tracker is None:
            tracker = self.start()
            object.__setattr__(self, "_tracker", tracker)
        return tracker.detect(bgr, depth_m, camera, time)


def _suppress(dets: list[Detection]) -> list[Detection]:
    """Best first; a candidate whose centre lies within a better one's radius is dropped
    (the colour blob and the streak blob of the same ball)."""
    kept: list[Detection] = []
    for d in sorted(dets, key=lambda d: -d.score):
        if all(math.hypot(d.pixel[0] - k.pixel[0], d.pixel[1] - k.pixel[1])
               > max(k.radius_px or 0.0, d.radius_px or 0.0) for k in kept):
            kept.append(d)
    return kept


class Tracker:
    """The state of one tracked sequence (see the module docstring)."""

    def __init__(self, params: TrackerDetector, predictor: Predictor | None = None) -> None:
        self.p = params
        self.predictor = predictor
        self.background = Background(params.motion)
        ref = params.ref_hsv or reference_colour(params.hsv)
        self.ball_bgr = hsv_to_bgr(*ref)
        self.track: deque[tuple[float, float, float, float]] = deque(maxlen=params.history)
        self.missed = 0
        self.frame = 0

    # -- prediction ---------------------------------------------------------------------
    def predict(self, time: float) -> tuple[float, float, float, tuple[float, float]] | None:
        """``(u, v, sigma_px, velocity px/s)`` for ``time``, or ``None`` without a track."""
        if self.predictor is not None:
            got = self.predictor(time)
            if got is not None:
                return float(got[0]), float(got[1]), float(got[2]), (0.0, 0.0)
        if len(self.track) < self.p.confirm:
            return None
        t = np.array([x[0] for x in self.track]) - time
        uv = np.array([[x[1], x[2]] for x in self.track])
        deg = min(2, len(t) - 1)
        if deg == 0 or np.ptp(t) <= 0:
            pos, vel = uv[-1], np.zeros(2)
        else:
            A = np.vander(t, deg + 1, increasing=True)  # columns 1, t, t^2 (t = 0 now)
            coef, *_ = np.linalg.lstsq(A, uv, rcond=None)
            pos, vel = coef[0], coef[1]
        sigma = self.p.gate_px * (1 + self.missed)
        return float(pos[0]), float(pos[1]), sigma, (float(vel[0]), float(vel[1]))

    def _roi(self, pred, shape) -> tuple[int, int, int, int] | None:
        if pred is None:
            return None
        H, W = shape
        r = 2 * (np.median([x[3] for x in self.track]) if self.track else self.p.gate_px)
        half = self.p.search_sigmas * pred[2] + r
        return (max(0, int(pred[0] - half)), max(0, int(pred[1] - half)),
                min(W, int(pred[0] + half) + 1), min(H, int(pred[1] + half) + 1))

    def _outside(self, centre: tuple[float, float], shape: tuple[int, int]) -> bool:
        """Whether a fitted centre ``(u, v)`` px lies more than ``max_outside_px`` outside the
        image ``(H, W)``: the ball is mostly out of view and its centre an extrapolation of a
        short arc of outline, so it is not reported (a miss rather than a misplaced ball)."""
        H, W = shape
        m = self.p.max_outside_px
        return not (-m <= centre[0] <= W - 1 + m and -m <= centre[1] <= H - 1 + m)

    # -- per frame ----------------------------------------------------------------------
    def detect(self, bgr: np.ndarray, depth_m: np.ndarray | None, camera: Camera,
               time: float | None = None) -> list[Detection]:
        """Candidates of this frame, best first; only the first may extend the track."""
        check_frame(bgr, depth_m, camera, need_bgr=True)
        time = float(self.frame if time is None else time)
        self.frame += 1
        pred = self.predict(time)
        colour = hsv_mask(bgr, self.p.hsv)
        self.background.prepare(bgr)
        streak = self.background.streak_mask(self.ball_bgr, self._roi(pred, bgr.shape[:2]))
        moving = self.background.motion_mask()
        dets = []
        for mask in (colour, streak):
            if mask is None:
                continue
            mask = clean_mask(mask, self.p.close_size, self.p.open_size)
            for blob in find_blobs(mask, self.p.min_area, max_blobs=4 * self.p.max_candidates):
                d = self._candidate(blob, colour, moving, pred, camera)
                if d is not None:
                    dets.append(d)
        dets = _suppress(dets)
        dets = dets[: self.p.max_candidates]
        if dets and dets[0].score >= self.p.score.min_score:
            best = dets[0]
            self.track.append((time, best.pixel[0], best.pixel[1], best.radius_px))
            self.missed = 0
        else:
            dets = [d for d in dets if d.score >= self.p.score.min_score]
            self.missed += 1
            if self.missed > self.p.max_missed:
                self.track.clear()
                self.missed = 0
        self.background.update()
        return dets

    def _candidate(self, blob, colour, moving, pred, camera: Camera) -> Detection | None:
        sp = self.p.score
        shape = ball_shape(blob, colour.shape, self.p.geometry)
        in_hsv = colour[blob.vs, blob.us] > 0
        terms = {"colour": float(np.mean(np.where(in_hsv, 1.0, sp.mix_weight)))}
        align = 1.0
        if shape.streak_px > 0 and pred is not None and math.hypot(*pred[3]) > 1e-6:
            vu, vv = pred[3]
            cos = abs(math.cos(blob.orientation) * vu + math.sin(blob.orientation) * vv)
            align = 1.0 - sp.misalign_penalty * (1.0 - cos / math.hypot(vu, vv))
        terms["shape"] = shape.fill * align
        r_exp = (float(np.median([x[3] for x in self.track]))
                 if len(self.track) >= self.p.confirm else None)
        terms["size"] = sp.size_term(shape.radius, r_exp)
        terms["motion"] = (sp.neutral if moving is None
                           else float(np.mean(moving[blob.vs, blob.us])))
        dist = None if pred is None else math.hypot(shape.centre[0] - pred[0],
                                                    shape.centre[1] - pred[1])
        terms["track"] = sp.track_term(dist, pred[2] if pred else 1.0)
        if terms["size"] == 0.0 or self._outside(shape.centre, colour.shape):
            return None
        flags = tuple(f for f, on in (("edge_clipped", shape.edge_clipped),
                                      ("occluded", shape.occluded),
                                      ("streak", shape.streak_px > 0)) if on)
        K = camera.intrinsics.K
        point = None
        if not shape.edge_clipped:  # a clipped disc's radius is not the ball's
            D = range_from_radius(0.5 * (K[0, 0] + K[1, 1]), shape.radius, self.p.ball_radius)
            point = point_from_pixel(K, shape.centre, D)
        speed = (shape.streak_px / self.p.exposure) if self.p.exposure > 0 else None
        return Detection(
            pixel=shape.centre, area=blob.area, detector=self.p.name, score=sp.total(terms),
            circularity=blob.circularity, axes=blob.axes, orientation=blob.orientation,
            bbox=blob.bbox, point_cam=point, depth=None if point is None else float(point[2]),
            radius_px=shape.radius, flags=flags, terms=terms, streak_px=shape.streak_px,
            image_speed=speed)
