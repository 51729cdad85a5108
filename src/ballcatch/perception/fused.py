"""Colour + depth fusion (SPEC §10.3): colour blobs kept only when the depth agrees
that they are a ball of the known radius flying free.

For each colour blob (relaxed circularity) with a 3-D centre from the depth
(:mod:`~ballcatch.perception.sphere_fit`), at centre range D:

1. *size*: the expected silhouette radius r = f R / sqrt(D^2 - R^2) (px) must match
   the blob: minor semi-axis b in [``size_lo``, ``size_hi``] r, major semi-axis
   a <= ``max_elongation`` r (motion blur stretches a ball along its path, never
   across it);
2. *depth support*: at least ``min_depth_fraction`` of the blob's expected interior
   pixels have usable depth;
3. *depth spread*: the per-pixel centre ranges agree, robust spread <=
   max(``spread_floor``, ``spread_sigmas`` sigma(z)) with the Kinect sigma(z) = k z^2;
4. *free in space*: in a ring of ``ring`` (inner, outer) x r around the centroid,
   at least ``min_free_fraction`` of the pixels have no depth or depth beyond the
   ball's front by more than max(``ring_margin``, 4 sigma(z)) — a patch on a wall,
   an object on the floor or a ball still in the hand fail here.

A ball seen against a same-coloured object behind it merges with it in the colour
mask. So a blob whose depths fall into separate layers (a gap of more than
``layer_gap`` m between sorted depths; one ball spans about R plus noise) is
split: each layer's pixels are closed and split into blobs again, and those are
tested instead of the whole blob.

Survivors are ranked by how well the size matches (then circularity).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ballcatch.perception.camera import Camera
from ballcatch.perception.color import Blob, ColorDetector, clean_mask, find_blobs
from ballcatch.perception.detection import Detection, check_frame


def _default_color() -> ColorDetector:
    return ColorDetector(min_circularity=0.5, max_candidates=16, name="fused")


@dataclass(frozen=True)
class FusedDetector:
    """Colour blobs confirmed by depth. See the module docstring for the tests."""

    color: ColorDetector = field(default_factory=_default_color)
    size_lo: float = 0.35
    size_hi: float = 1.45
    max_elongation: float = 3.0
    min_depth_fraction: float = 0.25
    noise_k: float = 1.6e-3  # sigma(z) = k z^2 (m), as the Kinect model
    spread_floor: float = 0.5 * 0.035
    spread_sigmas: float = 3.0
    ring: tuple[float, float] = (1.5, 2.3)
    ring_margin: float = 0.10
    min_free_fraction: float = 0.7
    layer_gap: float = 0.15
    name: str = "fused"

    @property
    def ball_radius(self) -> float:
        return self.color.ball_radius

    def check(self, blob: Blob, det: Detection, depth_m: np.ndarray, camera: Camera
              ) -> tuple[bool, float, str]:
        """(accepted, score, reason) for one colour candidate with depth."""
        if det.point_cam is None:
            return False, 0.0, "no depth"
        intr = camera.intrinsics
        R = self.ball_radius
        c = det.point_cam
        D = float(np.linalg.norm(c))
        if D <= R * 1.05:
            return False, 0.0, "too close"
        f = math.sqrt(intr.fx * intr.fy)
        r_exp = f * R / math.sqrt(D * D - R * R)
        a, b = blob.axes
        ratio = b / r_exp
        if not (self.size_lo <= ratio <= self.size_hi):
            return False, 0.0, f"size: minor axis {b:.1f} px vs {r_exp:.1f} px expected"
        if a > self.max_elongation * r_exp:
            return False, 0.0, f"elongated: major axis {a:.1f} px vs {r_exp:.1f} px"
        expected_inner = math.pi * (0.85 * r_exp) ** 2
        if det.n_depth < max(3.0, self.min_depth_fraction * expected_inner):
            return False, 0.0, f"depth support: {det.n_depth} samples"
        z = float(c[2])
        sigma = self.noise_k * z * z
        if det.spread is not None and det.spread > max(self.spread_floor,
                                                       self.spread_sigmas * sigma):
            return False, 0.0, f"depth spread {det.spread * 100:.1f} cm"
        # free in space: the ring around the blob is empty or well behind the ball
        u, v = det.pixel
        r_in, r_out = self.ring[0] * r_exp, self.ring[1] * r_exp
        u0, u1 = max(0, int(u - r_out)), min(intr.width, int(u + r_out) + 2)
        v0, v1 = max(0, int(v - r_out)), min(intr.height, int(v + r_out) + 2)
        if u0 >= u1 or v0 >= v1:
            return False, 0.0, "ring outside the image"
        uu = np.arange(u0, u1) - u
        vv = np.arange(v0, v1) - v
        d2 = uu[None, :] ** 2 + vv[:, None] ** 2
        ring = (d2 >= r_in * r_in) & (d2 <= r_out * r_out)
        zr = depth_m[v0:v1, u0:u1][ring]
        if zr.size == 0:
            return False, 0.0, "empty ring"
        front = z - R
        margin = max(self.ring_margin, 4.0 * sigma)
        with np.errstate(invalid="ignore"):
            free = ~(zr > 0) | (zr > front + margin)
        frac = float(np.count_nonzero(free)) / zr.size
        if frac < self.min_free_fraction:
            return False, 0.0, f"not free: {frac:.2f} of the ring is near the ball"
        score = math.exp(-0.5 * (math.log(ratio) / 0.15) ** 2) * min(1.0, blob.circularity)
        return True, score, "ok"

    def split_by_depth(self, blob: Blob, depth_m: np.ndarray) -> list[Blob]:
        """Sub-blobs of ``blob``, one set per depth layer (see the module docstring)."""
        z = depth_m[blob.vs, blob.us]
        with np.errstate(invalid="ignore"):
            ok = z > 0
        if np.count_nonzero(ok) < 2:
            return []
        zs = np.sort(z[ok])
        cuts = zs[:-1][np.diff(zs) > self.layer_gap]
        if cuts.size == 0:
            return []
        edges = np.concatenate(([-np.inf], cuts, [np.inf]))
        u0, v0, w, h = blob.bbox
        out = []
        col = self.color
        for lo, hi in zip(edges[:-1], edges[1:], strict=True):
            sel = ok & (z > lo) & (z <= hi)
            if np.count_nonzero(sel) < col.min_area / 2:
                continue
            region = np.zeros((h, w), dtype=np.uint8)
            region[blob.vs[sel] - v0, blob.us[sel] - u0] = 255
            region = clean_mask(region, col.close_size, 0)
            for b in find_blobs(region, col.min_area):
                if b.circularity >= col.min_circularity:
                    out.append(Blob(b.area, (b.centroid[0] + u0, b.centroid[1] + v0), b.axes,
                                    b.orientation, b.perimeter, b.circularity,
                                    (b.bbox[0] + u0, b.bbox[1] + v0, b.bbox[2], b.bbox[3]),
                                    b.us + u0, b.vs + v0))
        return out

    def detect(self, bgr: np.ndarray | None, depth_m: np.ndarray | None,
               camera: Camera) -> list[Detection]:
        check_frame(bgr, depth_m, camera, need_bgr=True, need_depth=True)
        col = self.color
        out = []
        for blob in col.blobs(bgr)[: col.max_candidates]:
            # a blob spanning separate depth layers is several objects: test its layers
            for part in self.split_by_depth(blob, depth_m) or [blob]:
                det = col.to_detection(part, depth_m, camera)
                ok, score, _ = self.check(part, det, depth_m, camera)
                if ok:
                    out.append(replace(det, score=score, detector=self.name))
        out.sort(key=lambda d: -d.score)
        return out
