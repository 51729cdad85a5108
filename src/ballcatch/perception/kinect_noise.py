"""Kinect v1 depth error model: noise growing with z^2, disparity quantisation, range, holes.

- Random error: zero-mean Gaussian with ``sigma(z) = k z^2`` (m), ``k = 1.6e-3 /m``:
  1.6 mm at 1 m, 1.4 cm at 3 m, 4.0 cm at 5 m (SPEC §5: "about 1.5 mm at 1 m to
  about 4 cm at 5 m"; no single k gives both ends, we match the far end where it
  matters for the 3-D error budget).
- Quantisation: the Kinect measures disparity in 1/8 px steps with a baseline
  b = 7.5 cm and an IR focal length of 580 px, so depth comes in steps of
  ``z^2 / (8 f b)`` = 2.9 mm at 1 m, 2.6 cm at 3 m, 7.2 cm at 5 m
  (Khoshelham & Elberink 2012); the driver then rounds to whole millimetres.
- Range: data only for 0.8 m <= z <= 4.5 m (practical range, SPEC §10); elsewhere 0.
- Holes are made by the renderer (projector shadows, depth edges, random dropouts),
  whose probabilities are fields here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class KinectDepthModel:
    """Parameters of the depth errors. Set ``k = 0`` and ``quantise = False`` for ideal depth."""

    k: float = 1.6e-3  # sigma(z) = k z^2, 1/m
    quantise: bool = True
    baseline: float = 0.075  # m, IR projector to IR camera
    ir_focal: float = 580.0  # px
    subpixel: int = 8  # disparity steps per pixel
    z_min: float = 0.8  # m
    z_max: float = 4.5  # m
    projector_offset: tuple[float, float, float] = (0.05, 0.0, 0.0)  # m, in the RGB optical frame
    edge_threshold: float = 0.04  # relative depth jump that makes a depth edge
    edge_dropout: float = 0.5  # probability a depth-edge pixel has no data
    dropout: float = 0.002  # probability any pixel has no data

    def __post_init__(self) -> None:
        for name in ("k", "baseline", "ir_focal", "z_min", "z_max", "edge_threshold"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"KinectDepthModel.{name} must be finite and >= 0, got {v!r}")
        if not self.z_min < self.z_max:
            raise ValueError(f"KinectDepthModel needs z_min < z_max, got {self.z_min}, "
                             f"{self.z_max}")
        for name in ("edge_dropout", "dropout"):
            v = float(getattr(self, name))
            if not 0 <= v <= 1:
                raise ValueError(f"KinectDepthModel.{name} must be a probability, got {v!r}")

    def sigma(self, z: np.ndarray) -> np.ndarray:
        """Standard deviation (m) of the random depth error at depth ``z`` (m), any shape."""
        z = np.asarray(z)
        return self.k * z * z

    def step(self, z: np.ndarray) -> np.ndarray:
        """Quantisation step (m) at depth ``z`` (m)."""
        z = np.asarray(z)
        return z * z / (self.subpixel * self.ir_focal * self.baseline)

    def apply(self, z: np.ndarray, rng: np.random.Generator,
              normals: np.ndarray | None = None) -> np.ndarray:
        """Measured depth (float32, m, whole mm, 0 = no data) of true depths ``z`` (``(H, W)``, m;
        ``inf``/0 = nothing there). Random error, quantisation and the range cut; no holes.

        ``normals``: standard normal numbers of ``z``'s shape to use instead of drawing
        them from ``rng`` (the renderer passes a window of its precomputed bank)."""
        z = np.asarray(z, dtype=np.float32)
        ok = np.isfinite(z) & (z > 0)
        zz = np.where(ok, z, np.float32(1.0))
        if self.k > 0:
            noise = (rng.standard_normal(z.shape, dtype=np.float32) if normals is None
                     else normals)
            zz = zz + np.float32(self.k) * zz * zz * noise
        if self.quantise:
            fb = np.float32(self.subpixel * self.ir_focal * self.baseline)
            with np.errstate(divide="ignore"):
                d = np.rint(fb / np.maximum(zz, np.float32(1e-3)))
                zz = fb / np.maximum(d, np.float32(1.0))
        zz = np.rint(zz * np.float32(1000.0)) * np.float32(1e-3)
        ok &= (zz >= self.z_min) & (zz <= self.z_max)
        return np.where(ok, zz, np.float32(0.0)).astype(np.float32, copy=False)


#: Ideal depth: no noise, no quantisation, no holes (still mm and range-limited).
IDEAL_DEPTH = KinectDepthModel(k=0.0, quantise=False, edge_dropout=0.0, dropout=0.0)
