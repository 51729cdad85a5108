"""Point-cloud ball detection (SPEC §10.2): a flying ball is a small cluster of occupied
voxels with an empty shell around it.

1. Cloud points (camera frame) go to the world frame; only those inside the work
   volume (an axis-aligned box, world frame: it excludes the floor, the far wall,
   whatever the user knows is never the ball) are kept.
2. Voxelise: flat voxel index per point, ``np.bincount`` gives the point count of
   every voxel of the volume. A voxel is *occupied* when it holds at least
   ``min_points`` points (stray noisy points do not occupy anything).
3. The 3-D mask test, centred on every occupied voxel v: the *core* is the cube
   of (2 ``core_half`` + 1)^3 voxels around v, the *shell* the ``shell`` voxels
   thick layer around the core. v is a candidate when no occupied voxel lies in
   the shell and the core holds at least ``min_core_points`` points. Both counts
   come from one vectorised range query (``scipy.spatial.cKDTree`` over the
   occupied voxels' integer coordinates, Chebyshev metric) — no per-point loop.
   Defaults from the ball radius R: voxel 1.7 R (6 cm), core 3 voxels (18 cm:
   the 7 cm ball plus the depth noise and disparity quantisation that stretch it
   along the rays to ~16 cm at 4.4 m), shell 1 voxel.
4. Candidates whose cores overlap are merged (most points wins); the centre is
   fitted to the core's points with the known radius
   (:func:`~ballcatch.perception.sphere_fit.centre_from_points`), and the cluster
   must be ball-sized across the line of sight: the 90th percentile of the points'
   distance from the centre ray at most ``max_lateral`` R (a 5 cm hand fails).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from ballcatch.perception.camera import Camera, depth_to_cloud
from ballcatch.perception.detection import BALL_RADIUS, Detection, check_frame
from ballcatch.perception.sphere_fit import centre_from_points


def _box(values, what: str) -> np.ndarray:
    a = np.array(values, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"work volume {what} must be 3 finite numbers, got {values!r}")
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class CloudDetector:
    """Voxel + empty-shell ball detector on organised or unorganised clouds.

    ``volume_lo``, ``volume_hi`` ``(3,)`` m, world: the work volume. ``voxel`` (m).
    ``core_half``, ``shell`` (voxels). ``min_points``: points for a voxel to be
    occupied. ``min_core_points``: points in the core. ``ball_radius`` (m).
    """

    volume_lo: np.ndarray = field(default_factory=lambda: _box((-1.5, 0.2, 0.1), "lo"))
    volume_hi: np.ndarray = field(default_factory=lambda: _box((1.5, 4.2, 2.6), "hi"))
    voxel: float = 1.7 * BALL_RADIUS
    core_half: int = 1
    shell: int = 1
    min_points: int = 3
    min_core_points: int = 8
    ball_radius: float = BALL_RADIUS
    max_lateral: float = 1.2
    max_candidates: int = 8
    name: str = "cloud"

    def __post_init__(self) -> None:
        lo, hi = _box(self.volume_lo, "lo"), _box(self.volume_hi, "hi")
        if not np.all(lo < hi):
            raise ValueError(f"work volume needs lo < hi on every axis, got {lo}, {hi}")
        object.__setattr__(self, "volume_lo", lo)
        object.__setattr__(self, "volume_hi", hi)
        if not (math.isfinite(self.voxel) and self.voxel > 0):
            raise ValueError(f"voxel size must be > 0 m, got {self.voxel!r}")
        if self.core_half < 0 or self.shell < 1 or self.min_points < 1:
            raise ValueError("need core_half >= 0, shell >= 1, min_points >= 1")
        dims = np.ceil((hi - lo) / self.voxel).astype(np.int64)
        if int(np.prod(dims)) > 50_000_000:
            raise ValueError(f"work volume has {int(np.prod(dims))} voxels; enlarge the voxel")
        object.__setattr__(self, "_dims", tuple(int(d) for d in dims))

    @property
    def dims(self) -> tuple[int, int, int]:
        """Voxel grid size ``(nx, ny, nz)``."""
        return self._dims  # type: ignore[attr-defined]

    def detect(self, bgr: np.ndarray | None, depth_m: np.ndarray | None,
               camera: Camera) -> list[Detection]:
        check_frame(bgr, depth_m, camera, need_bgr=False, need_depth=True)
        return self.detect_cloud(depth_to_cloud(camera.intrinsics, depth_m), camera)

    def detect_cloud(self, cloud_cam: np.ndarray, camera: Camera) -> list[Detection]:
        """Balls in a cloud ``(H, W, 3)`` or ``(N, 3)`` (m, camera frame; NaN = no point)."""
        pts = np.asarray(cloud_cam).reshape(-1, 3)
        if pts.dtype != np.float32 and pts.dtype != np.float64:
            pts = pts.astype(np.float32)
        if pts.shape[0] == 0:
            return []
        T = camera.cam2world
        dt = pts.dtype
        # voxel coordinates straight from camera coordinates: (R p + t - lo) / voxel, one
        # axis at a time (a (N, 3) @ (3, 3) matmul goes through multi-threaded BLAS and
        # is erratic on a loaded machine). NaN points and points outside the volume
        # get out-of-range indices; negative int32 wrap to huge uint32.
        A = (T[:3, :3] / self.voxel).astype(dt)
        b = ((T[:3, 3] - self.volume_lo) / self.voxel).astype(dt)
        x, y, z = pts[:, 0], pts[:, 1], pts[:, 2]
        dims = self.dims
        nx, ny, nz = dims
        idx: list[np.ndarray | None] = [None, None, None]
        with np.errstate(invalid="ignore"):
            # the world-z test first (it removes the floor), then compact and do x, y
            for a in (2, 1, 0):
                g = x * A[a, 0]
                g += y * A[a, 1]
                g += z * A[a, 2]
                g += b[a]
                np.floor(g, out=g)
                ia = g.astype(np.int32)
                keep = np.flatnonzero(ia.view(np.uint32) < dims[a])
                idx = [None if i is None else i[keep] for i in idx]
                idx[a] = ia[keep]
                if keep.size == 0:
                    return []
                x, y, z = x[keep], y[keep], z[keep]
        ijk = np.stack(idx, axis=-1)
        pts = np.stack((x, y, z), axis=-1)
        flat = (ijk[:, 0].astype(np.int64) * ny + ijk[:, 1]) * nz + ijk[:, 2]
        counts = np.bincount(flat, minlength=nx * ny * nz)
        occ_flat = np.flatnonzero(counts >= self.min_points)
        if occ_flat.size == 0:
            return []
        occ = np.stack(np.unravel_index(occ_flat, (nx, ny, nz)), axis=-1)
        occ_counts = counts[occ_flat]
        tree = cKDTree(occ)
        r_core, r_out = self.core_half, self.core_half + self.shell
        n_out = tree.query_ball_point(occ, r_out, p=np.inf, return_length=True)
        n_core = tree.query_ball_point(occ, r_core, p=np.inf, return_length=True)
        cand = np.flatnonzero(n_out == n_core)
        if cand.size == 0:
            return []
        members = tree.query_ball_point(occ[cand], r_core, p=np.inf)
        core_points = np.array([occ_counts[m].sum() for m in members])
        order = np.argsort(-core_points, kind="stable")
        chosen: list[int] = []
        for i in order:
            if core_points[i] < self.min_core_points or len(chosen) >= self.max_candidates:
                break
            v = occ[cand[i]]
            if any(np.max(np.abs(occ[cand[j]] - v)) <= 2 * r_core for j in chosen):
                continue
            chosen.append(int(i))
        detections = []
        intr = camera.intrinsics
        for i in chosen:
            v = occ[cand[i]]
            inside = np.all(np.abs(ijk - v) <= r_core, axis=1)
            core = pts[inside].astype(np.float64)
            est = centre_from_points(core, core.mean(axis=0), self.ball_radius, interior=0.95)
            if est is None or est.lateral_p90 > self.max_lateral * self.ball_radius:
                continue
            c = est.centre
            u = intr.fx * c[0] / c[2] + intr.cx
            vv = intr.fy * c[1] / c[2] + intr.cy
            detections.append(Detection(
                pixel=(float(u), float(vv)), area=float(core.shape[0]), detector=self.name,
                score=float(core.shape[0]), depth=float(c[2]), point_cam=c,
                n_depth=est.n_used, spread=est.spread))
        return detections
