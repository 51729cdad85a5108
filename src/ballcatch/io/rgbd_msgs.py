"""Pixels and point clouds <-> the byte layouts of sensor_msgs/Image and PointCloud2 (no ROS).

Pure NumPy on the message fields (``encoding``, ``height``, ``width``, ``step``,
``data``; a cloud's ``fields``, ``point_step``, ``row_step``), so the vision
node and the offline replay (rosbags messages) share them, and ``rospy.numpy_msg``
(broken with NumPy >= 2.3) is not needed.

Frames: images are ``(H, W, 3)`` uint8 in OpenCV's BGR order; organised clouds
``(H, W, 3)`` float32 m in the camera optical frame (z forward), NaN where the
sensor has no depth (the ROS convention for organised clouds).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

#: sensor_msgs/PointField datatype codes -> NumPy dtypes.
POINTFIELD_DTYPES = {1: np.int8, 2: np.uint8, 3: np.int16, 4: np.uint16, 5: np.int32,
                     6: np.uint32, 7: np.float32, 8: np.float64}
FLOAT32 = 7

#: Encodings read by :func:`image_to_bgr`: channel order per encoding.
COLOUR_ENCODINGS = {"rgb8": (2, 1, 0), "bgr8": (0, 1, 2), "rgba8": (2, 1, 0), "bgra8": (0, 1, 2)}


@dataclass(frozen=True)
class CloudField:
    """One sensor_msgs/PointField: ``name``, byte ``offset``, ``datatype`` code, ``count``."""

    name: str
    offset: int
    datatype: int
    count: int = 1


#: The fields written by :func:`xyz_to_cloud`: x, y, z float32, 12 bytes a point.
XYZ_FIELDS = (CloudField("x", 0, FLOAT32), CloudField("y", 4, FLOAT32), CloudField("z", 8, FLOAT32))


def _bytes_view(data) -> np.ndarray:
    """A flat uint8 view of message bytes (rospy: bytes; rosbags: a uint8 array; else a list)."""
    if isinstance(data, np.ndarray):
        return data.reshape(-1).view(np.uint8) if data.dtype.itemsize == 1 else \
            np.frombuffer(data.tobytes(), dtype=np.uint8)
    if isinstance(data, (bytes, bytearray, memoryview)):
        return np.frombuffer(data, dtype=np.uint8)
    return np.asarray(data, dtype=np.uint8).reshape(-1)


def bgr_to_rgb8(bgr: np.ndarray) -> tuple[int, int, int, bytes]:
    """``(height, width, step, data)`` of an ``rgb8`` Image holding ``bgr`` ``(H, W, 3)`` uint8."""
    bgr = np.asarray(bgr)
    if bgr.ndim != 3 or bgr.shape[2] != 3 or bgr.dtype != np.uint8:
        raise ValueError(f"need a (H, W, 3) uint8 BGR image, got {bgr.shape} {bgr.dtype}")
    h, w, _ = bgr.shape
    return h, w, 3 * w, np.ascontiguousarray(bgr[:, :, ::-1]).tobytes()


def image_to_bgr(encoding: str, height: int, width: int, step: int, data,
                 is_bigendian: int = 0) -> np.ndarray:
    """The ``(H, W, 3)`` uint8 BGR image of an Image message (rgb8, bgr8, rgba8, bgra8)."""
    del is_bigendian  # 8-bit channels: no byte order
    if encoding not in COLOUR_ENCODINGS:
        raise ValueError(f"unsupported image encoding {encoding!r}; "
                         f"supported: {', '.join(COLOUR_ENCODINGS)}")
    channels = 4 if encoding.endswith("a8") else 3
    buf = _bytes_view(data)
    if height <= 0 or width <= 0 or step < channels * width or buf.size < step * height:
        raise ValueError(f"image data of {buf.size} bytes does not hold {height} rows of "
                         f"step {step} for width {width} ({encoding})")
    rows = buf[: step * height].reshape(height, step)[:, : channels * width]
    pix = rows.reshape(height, width, channels)
    return np.ascontiguousarray(pix[:, :, list(COLOUR_ENCODINGS[encoding])])


def xyz_to_cloud(points: np.ndarray) -> tuple[int, int, tuple[CloudField, ...], int, int, bytes]:
    """``(height, width, fields, point_step, row_step, data)`` of an organised cloud of
    ``points`` ``(H, W, 3)`` (m; NaN = no data), little-endian float32 x, y, z."""
    p = np.asarray(points)
    if p.ndim != 3 or p.shape[2] != 3:
        raise ValueError(f"need an organised cloud (H, W, 3), got {p.shape}")
    h, w, _ = p.shape
    data = np.ascontiguousarray(p, dtype="<f4").tobytes()
    return h, w, XYZ_FIELDS, 12, 12 * w, data


def cloud_to_xyz(height: int, width: int, fields: Sequence, point_step: int, row_step: int,
                 data, is_bigendian: bool = False) -> np.ndarray:
    """The ``(H, W, 3)`` float32 x, y, z of a PointCloud2 (any layout holding float fields x, y, z).

    ``fields``: objects with ``name``, ``offset``, ``datatype`` (PointField-like).
    """
    by_name = {f.name: f for f in fields}
    missing = [n for n in "xyz" if n not in by_name]
    if missing:
        raise ValueError(f"point cloud lacks fields {missing}; has {sorted(by_name)}")
    buf = _bytes_view(data)
    if height <= 0 or width <= 0 or point_step <= 0 or row_step < point_step * width \
            or buf.size < row_step * height:
        raise ValueError(f"cloud data of {buf.size} bytes does not hold {height} x {width} "
                         f"points (point_step {point_step}, row_step {row_step})")
    order: Literal[">", "<"] = ">" if is_bigendian else "<"
    out = np.empty((height, width, 3), dtype=np.float32)
    rows = buf[: row_step * height].reshape(height, row_step)[:, : point_step * width]
    for i, name in enumerate("xyz"):
        f = by_name[name]
        dt = POINTFIELD_DTYPES.get(int(f.datatype))
        if dt is None or np.dtype(dt).kind != "f":
            raise ValueError(f"cloud field {name} must be float32 or float64, got datatype "
                             f"{f.datatype}")
        size = np.dtype(dt).itemsize
        if f.offset + size > point_step:
            raise ValueError(f"cloud field {name} at offset {f.offset} overruns point_step "
                             f"{point_step}")
        col = rows.reshape(height, width, point_step)[:, :, f.offset:f.offset + size]
        out[..., i] = np.ascontiguousarray(col).view(np.dtype(dt).newbyteorder(order))[..., 0]
    return out


def cloud_depth(points: np.ndarray) -> np.ndarray:
    """Depth image ``(H, W)`` float32 m (camera z) of an organised cloud; 0 where no data."""
    z = np.asarray(points)[..., 2].astype(np.float32, copy=True)
    with np.errstate(invalid="ignore"):
        z[~(np.isfinite(z) & (z > 0))] = 0.0
    return z
