"""Camera calibration (SPEC §10.5): intrinsics from chessboard views, extrinsics from known
3-D <-> 2-D point pairs, and a synthetic chessboard renderer to test both.

Chessboard convention: ``pattern = (columns, rows)`` of *inner* corners (9 x 6 by
default, i.e. a board of 10 x 7 squares); board frame x along the columns, y along
the rows, z into the board; corner (i, j) of row i, column j at
(j square, i square, 0) m. The 180-degree symmetry of the corner grid makes the
order OpenCV finds the corners in irrelevant for calibration.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from ballcatch.perception.camera import CameraIntrinsics, invert_transform, make_transform

PATTERN = (9, 6)


def board_points(pattern: tuple[int, int] = PATTERN, square: float = 0.025) -> np.ndarray:
    """Inner-corner coordinates ``(rows*cols, 3)`` (m, board frame), row-major."""
    cols, rows = pattern
    j, i = np.meshgrid(np.arange(cols), np.arange(rows))
    return np.stack((j.ravel() * square, i.ravel() * square, np.zeros(rows * cols)),
                    axis=-1).astype(np.float64)


def find_corners(image: np.ndarray, pattern: tuple[int, int] = PATTERN) -> np.ndarray | None:
    """Sub-pixel inner corners ``(rows*cols, 2)`` px of a chessboard in a grey or BGR image,
    or ``None`` when the board is not found."""
    gray = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
    found, corners = cv2.findChessboardCorners(gray, pattern, flags=flags)
    if not found:
        return None
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 1e-3)
    corners = cv2.cornerSubPix(gray, corners, (5, 5), (-1, -1), criteria)
    return corners.reshape(-1, 2).astype(np.float64)


@dataclass(frozen=True, eq=False)
class CalibrationResult:
    """``intrinsics`` (with the estimated distortion), ``rms`` reprojection error (px),
    ``found`` per input image, ``board2cam`` ``(n_used, 4, 4)`` pose of each used view."""

    intrinsics: CameraIntrinsics
    rms: float
    found: tuple[bool, ...]
    board2cam: np.ndarray


def calibrate(images: Sequence[np.ndarray], pattern: tuple[int, int] = PATTERN,
              square: float = 0.025, fix_k3: bool = True) -> CalibrationResult:
    """Intrinsics from chessboard views (``cv2.calibrateCamera``). All images must share one
    size; at least 3 views with the board found are needed."""
    if not images:
        raise ValueError("no images given")
    size = images[0].shape[:2]
    for k, im in enumerate(images):
        if im.shape[:2] != size:
            raise ValueError(f"image {k} is {im.shape[1]}x{im.shape[0]}, the first is "
                             f"{size[1]}x{size[0]}: all views must share one size")
    obj = board_points(pattern, square).astype(np.float32)
    obj_pts, img_pts, found = [], [], []
    for im in images:
        c = find_corners(im, pattern)
        found.append(c is not None)
        if c is not None:
            obj_pts.append(obj)
            img_pts.append(c.astype(np.float32).reshape(-1, 1, 2))
    if len(img_pts) < 3:
        raise ValueError(f"chessboard {pattern[0]}x{pattern[1]} found in {len(img_pts)} of "
                         f"{len(images)} images; need at least 3")
    h, w = size
    flags = cv2.CALIB_FIX_K3 if fix_k3 else 0
    rms, K, dist, rvecs, tvecs = cv2.calibrateCamera(obj_pts, img_pts, (w, h), None, None,
                                                     flags=flags)
    poses = np.stack([make_transform(cv2.Rodrigues(r)[0], t.ravel())
                      for r, t in zip(rvecs, tvecs, strict=True)])
    intr = CameraIntrinsics.from_K(K, w, h, tuple(float(x) for x in dist.ravel()[:5]))
    return CalibrationResult(intr, float(rms), tuple(found), poses)


def extrinsics_from_points(points_world: np.ndarray, pixels: np.ndarray,
                           intrinsics: CameraIntrinsics) -> tuple[np.ndarray, float]:
    """``cam2world`` ``(4, 4)`` from world points ``(N, 3)`` (m) and their pixels ``(N, 2)``
    (``cv2.solvePnP``, N >= 4, then refined), and the reprojection RMS (px)."""
    P = np.ascontiguousarray(points_world, dtype=np.float64).reshape(-1, 3)
    px = np.ascontiguousarray(pixels, dtype=np.float64).reshape(-1, 2)
    if P.shape[0] != px.shape[0]:
        raise ValueError(f"{P.shape[0]} world points but {px.shape[0]} pixels")
    if P.shape[0] < 4:
        raise ValueError(f"solvePnP needs at least 4 point pairs, got {P.shape[0]}")
    if not (np.all(np.isfinite(P)) and np.all(np.isfinite(px))):
        raise ValueError("point pairs must be finite")
    K = intrinsics.K
    dist = np.asarray(intrinsics.distortion, dtype=np.float64)
    method = cv2.SOLVEPNP_ITERATIVE if P.shape[0] >= 6 else cv2.SOLVEPNP_EPNP
    ok, rvec, tvec = cv2.solvePnP(P, px, K, dist, flags=method)
    if not ok:
        raise ValueError("solvePnP found no pose for these point pairs")
    rvec, tvec = cv2.solvePnPRefineLM(P, px, K, dist, rvec, tvec)
    proj, _ = cv2.projectPoints(P, rvec, tvec, K, dist)
    rms = float(np.sqrt(np.mean(np.sum((proj.reshape(-1, 2) - px) ** 2, axis=1))))
    world2cam = make_transform(cv2.Rodrigues(rvec)[0], tvec.ravel())
    return invert_transform(world2cam), rms


# --------------------------------------------------------------------------- synthetic boards


def board_texture(pattern: tuple[int, int] = PATTERN, px_per_square: int = 64,
                  margin_squares: float = 1.0) -> tuple[np.ndarray, float]:
    """A grey chessboard texture with a white margin, and the texture-pixel coordinate of
    the first inner corner (px; the same on both axes)."""
    cols, rows = pattern
    nsq_x, nsq_y = cols + 1, rows + 1
    m = int(round(margin_squares * px_per_square))
    H = nsq_y * px_per_square + 2 * m
    W = nsq_x * px_per_square + 2 * m
    tex = np.full((H, W), 235, dtype=np.uint8)
    ii, jj = np.meshgrid(np.arange(nsq_y), np.arange(nsq_x), indexing="ij")
    for i, j in zip(ii.ravel(), jj.ravel(), strict=True):
        if (i + j) % 2 == 0:
            y0, x0 = m + i * px_per_square, m + j * px_per_square
            tex[y0:y0 + px_per_square, x0:x0 + px_per_square] = 25
    return tex, float(m + px_per_square) - 0.5


def render_board(intrinsics: CameraIntrinsics, board2cam: np.ndarray,
                 pattern: tuple[int, int] = PATTERN, square: float = 0.025, *,
                 rng: np.random.Generator | None = None, noise: float = 1.5,
                 supersample: int = 3, background: int = 120) -> np.ndarray:
    """Grey image ``(H, W)`` uint8 of a chessboard at pose ``board2cam`` ``(4, 4)`` seen by a
    pinhole camera (no distortion): the texture is warped by the plane's homography
    K [r1 r2 t] at ``supersample`` x resolution, area-averaged down, plus Gaussian noise."""
    pps = 64
    tex, first = board_texture(pattern, pps)
    s = supersample
    K = intrinsics.K.copy()
    K[0, 0] *= s
    K[1, 1] *= s
    K[0, 2] = (K[0, 2] + 0.5) * s - 0.5
    K[1, 2] = (K[1, 2] + 0.5) * s - 0.5
    T = np.asarray(board2cam, dtype=np.float64)
    # texture px -> board metres (corner (0, 0) at texture pixel `first`)
    S = np.array([[square / pps, 0, -first * square / pps],
                  [0, square / pps, -first * square / pps],
                  [0, 0, 1.0]])
    Hm = K @ np.column_stack((T[:3, 0], T[:3, 1], T[:3, 3])) @ S
    size = (intrinsics.width * s, intrinsics.height * s)
    big = cv2.warpPerspective(tex, Hm, size, flags=cv2.INTER_LINEAR,
                              borderMode=cv2.BORDER_CONSTANT, borderValue=background)
    img = cv2.resize(big, (intrinsics.width, intrinsics.height), interpolation=cv2.INTER_AREA)
    if rng is not None and noise > 0:
        img = np.clip(img + rng.normal(0, noise, img.shape), 0, 255).astype(np.uint8)
    return img


def board_pose(distance: float, tilt_x: float, tilt_y: float, shift=(0.0, 0.0),
               pattern: tuple[int, int] = PATTERN, square: float = 0.025) -> np.ndarray:
    """``board2cam`` ``(4, 4)`` of a board whose centre is ``distance`` m in front of the
    camera (plus a lateral ``shift`` (m, camera x, y)), tilted by ``tilt_x``, ``tilt_y`` (rad)
    about the camera x and y axes."""
    cols, rows = pattern
    cx, cy = tilt_x, tilt_y
    Rx = np.array([[1, 0, 0], [0, np.cos(cx), -np.sin(cx)], [0, np.sin(cx), np.cos(cx)]])
    Ry = np.array([[np.cos(cy), 0, np.sin(cy)], [0, 1, 0], [-np.sin(cy), 0, np.cos(cy)]])
    R = Ry @ Rx
    centre_b = np.array([(cols - 1) * square / 2, (rows - 1) * square / 2, 0.0])
    t = np.array([shift[0], shift[1], distance]) - R @ centre_b
    return make_transform(R, t)
