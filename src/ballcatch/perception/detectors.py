"""The detector registry: name -> detector class (SPEC §10: colour, point cloud, fused)."""

from __future__ import annotations

from dataclasses import replace

from ballcatch.perception.cloud import CloudDetector
from ballcatch.perception.color import ColorDetector
from ballcatch.perception.detection import Detector
from ballcatch.perception.fused import FusedDetector
from ballcatch.perception.hsv import HSVRange

#: Every detector by its registry name.
DETECTORS: dict[str, type] = {
    "color": ColorDetector,
    "cloud": CloudDetector,
    "fused": FusedDetector,
}


def make_detector(name: str, *, hsv: HSVRange | None = None,
                  ball_radius: float | None = None) -> Detector:
    """A detector by registry name with the common options (``hsv`` is ignored by ``cloud``)."""
    if name not in DETECTORS:
        raise ValueError(f"unknown detector {name!r}; valid: {', '.join(DETECTORS)}")
    if name == "color":
        det = ColorDetector()
        if hsv is not None:
            det = replace(det, hsv=hsv)
        if ball_radius is not None:
            det = replace(det, ball_radius=ball_radius)
        return det
    if name == "cloud":
        if ball_radius is None:
            return CloudDetector()
        return CloudDetector(voxel=1.7 * ball_radius, ball_radius=ball_radius)
    fused = FusedDetector()
    col = fused.color
    if hsv is not None:
        col = replace(col, hsv=hsv)
    if ball_radius is not None:
        col = replace(col, ball_radius=ball_radius)
        fused = replace(fused, spread_floor=0.5 * ball_radius)
    return replace(fused, color=col)
