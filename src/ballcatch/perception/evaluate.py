"""Scoring detectors on synthetic frames with ground truth.

Per frame the best detection (``detections[0]``) counts as

- a *hit* when its 3-D point is within ``match_radius`` of the true centre,
- a *false detection* when it exists but is farther than that (or the ball is not
  in the frame at all); a detection without a 3-D point is compared in pixels
  (within ``match_px``).

The detection rate is over frames whose truth is ``detectable`` (in view, in
range, unoccluded); errors are over hits.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from ballcatch.perception.camera import Camera
from ballcatch.perception.detection import Detector
from ballcatch.perception.synthetic import Frame


@dataclass(frozen=True, eq=False)
class Score:
    """Counts and errors of one detector over a frame set (errors in m, camera frame)."""

    frames: int
    detectable: int
    hits_detectable: int
    false_detections: int
    errors: np.ndarray  # (hits,) m, 3-D error of every hit
    depths: np.ndarray  # (hits,) m, true centre depth of every hit

    @property
    def detection_rate(self) -> float:
        return self.hits_detectable / self.detectable if self.detectable else 0.0

    @property
    def false_rate(self) -> float:
        return self.false_detections / self.frames if self.frames else 0.0

    def median_error(self, max_depth: float = np.inf) -> float | None:
        e = self.errors[self.depths <= max_depth]
        return float(np.median(e)) if e.size else None

    def summary(self) -> dict:
        return {"frames": self.frames, "detectable": self.detectable,
                "detection_rate": self.detection_rate, "false_rate": self.false_rate,
                "median_error_m": self.median_error(),
                "median_error_to_3.5m_m": self.median_error(3.5),
                "p95_error_m": float(np.percentile(self.errors, 95)) if self.errors.size
                else None}


def score(frames: Iterable[Frame], detector: Detector, camera: Camera,
          match_radius: float = 0.1, match_px: float = 10.0) -> Score:
    n = n_det = hits_det = false = 0
    errors, depths = [], []
    for f in frames:
        n += 1
        truth = f.truth
        dets = detector.detect(f.bgr, f.depth_m, camera)
        detectable = truth is not None and truth.detectable
        n_det += detectable
        if not dets:
            continue
        d = dets[0]
        present = truth is not None and truth.visible_fraction > 0
        if not present:
            false += 1
            continue
        if d.point_cam is not None:
            err = float(np.linalg.norm(d.point_cam - truth.in_cam))
            hit = err <= match_radius
        else:
            err = None
            hit = float(np.hypot(*(np.asarray(d.pixel) - truth.pixel))) <= match_px
        if hit:
            hits_det += detectable
            if err is not None:
                errors.append(err)
                depths.append(float(truth.in_cam[2]))
        else:
            false += 1
    return Score(n, n_det, hits_det, false, np.array(errors), np.array(depths))
