"""A ball's centre from depth samples on its visible surface (known radius).

A sample seen along a ray at angle alpha from the ray to the ball's centre, at
range s (m, along the ray), lies on the front of a sphere of radius R centred at
range D on the centre ray when

    s = D cos(alpha) - sqrt(R^2 - D^2 sin^2(alpha))
    =>  D = s cos(alpha) + sqrt(R^2 - s^2 sin^2(alpha))          (exact)

so each sample gives its own estimate of D; the median over the ball's interior
(samples with s sin(alpha) < ``interior`` R, away from the silhouette where depth
mixes with the background) is robust to holes, background pixels and noise.
Using the raw median depth plus R instead would be biased by about 0.3 R = 1 cm
(the median surface point of a disc is not the front-most point).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ballcatch.perception.camera import CameraIntrinsics


@dataclass(frozen=True, eq=False)
class SphereEstimate:
    """``centre`` ``(3,)`` m camera frame; ``n_used`` samples; ``spread`` (m): 1.4826 MAD of
    the per-sample centre ranges; ``surface_depth`` (m): median z of the samples used;
    ``lateral_p90`` (m): 90th percentile of all samples' distance from the centre ray
    (about 0.95 R for a fully seen ball, more for a bigger object)."""

    centre: np.ndarray
    n_used: int
    spread: float
    surface_depth: float
    lateral_p90: float


def _fit(s: np.ndarray, cos_a: np.ndarray, z: np.ndarray, c: np.ndarray, radius: float,
         interior: float, min_samples: int) -> SphereEstimate | None:
    sin2 = np.maximum(0.0, 1.0 - cos_a * cos_a)
    lateral2 = s * s * sin2
    inner = lateral2 < (interior * radius) ** 2
    n = int(np.count_nonzero(inner))
    if n < min_samples:
        return None
    D = s[inner] * cos_a[inner] + np.sqrt(radius * radius - lateral2[inner])
    d_med = float(np.median(D))
    mad = float(np.median(np.abs(D - d_med)))
    return SphereEstimate(centre=d_med * c, n_used=n, spread=1.4826 * mad,
                          surface_depth=float(np.median(z[inner])),
                          lateral_p90=float(np.sqrt(np.percentile(lateral2, 90))))


def centre_from_points(points_cam: np.ndarray, ray: np.ndarray, radius: float,
                       interior: float = 0.85, min_samples: int = 3) -> SphereEstimate | None:
    """Centre of a sphere of ``radius`` (m) whose front surface holds ``points_cam`` ``(n, 3)``
    (m, camera frame; rows with NaN or z <= 0 are ignored), the centre lying on ``ray``
    ``(3,)`` (any length, camera frame). ``None`` when fewer than ``min_samples`` usable."""
    p = np.asarray(points_cam, dtype=np.float64).reshape(-1, 3)
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(p).all(axis=1) & (p[:, 2] > 0)
    p = p[ok]
    if p.shape[0] < min_samples:
        return None
    c = np.asarray(ray, dtype=np.float64)
    c = c / np.linalg.norm(c)
    s = np.sqrt(np.einsum("ij,ij->i", p, p))
    return _fit(s, (p @ c) / s, p[:, 2], c, radius, interior, min_samples)


def centre_from_depth(intr: CameraIntrinsics, us: np.ndarray, vs: np.ndarray,
                      depth: np.ndarray, centroid: tuple[float, float], radius: float,
                      z_min: float = 0.0, z_max: float = np.inf, interior: float = 0.85,
                      min_samples: int = 3) -> SphereEstimate | None:
    """Centre from depth pixels: columns ``us`` ``(n,)``, rows ``vs`` ``(n,)`` (px) with depths
    ``depth`` ``(n,)`` (m, camera z; 0/NaN/outside [z_min, z_max] ignored); the centre is on
    the ray through ``centroid`` ``(u, v)`` px."""
    z = np.asarray(depth, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        ok = (z > max(z_min, 0.0)) & (z <= z_max)  # False for NaN
    if np.count_nonzero(ok) < min_samples:
        return None
    z = z[ok]
    x = (np.asarray(us, dtype=np.float64)[ok] - intr.cx) * (1.0 / intr.fx)
    y = (np.asarray(vs, dtype=np.float64)[ok] - intr.cy) * (1.0 / intr.fy)
    cx = (centroid[0] - intr.cx) / intr.fx
    cy = (centroid[1] - intr.cy) / intr.fy
    cn = np.sqrt(cx * cx + cy * cy + 1.0)
    rn = np.sqrt(x * x + y * y + 1.0)
    s = z * rn  # range along each pixel's ray
    cos_a = (x * cx + y * cy + 1.0) / (rn * cn)
    c = np.array([cx, cy, 1.0]) / cn
    return _fit(s, cos_a, z, c, radius, interior, min_samples)
