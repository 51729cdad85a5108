"""A static scene for the synthetic Kinect: floor, back wall, a thrower-shaped body,
optional same-coloured distractors; ray intersections vectorised over all pixels.

Primitives live in the world frame (m). Colours are BGR albedos in [0, 1]
(OpenCV channel order). Each intersection function takes a ray origin ``o``
``(3,)`` and directions ``D`` ``(N, 3)`` (any length) and returns the ray
parameter ``t`` ``(N,)`` (``inf`` for a miss; the hit point is ``o + t D``) and
the unit outward normals ``(N, 3)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: BGR albedos of the two ball colours of SPEC §10.1. Under the default
#: lighting they fall inside the blue / orange HSV presets: blue ~ (H 108, S 134,
#: V 200), orange ~ (H 13, S 166, V 160) in OpenCV units.
BALL_COLOURS: dict[str, tuple[float, float, float]] = {
    "blue": (0.80, 0.55, 0.38),
    "orange": (0.22, 0.40, 0.63),
}


@dataclass(frozen=True)
class Plane:
    point: tuple[float, float, float]
    normal: tuple[float, float, float]
    albedo: tuple[float, float, float]
    checker: float = 0.0  # checker square size (m) on the plane, 0 = plain
    checker_contrast: float = 0.15
    name: str = "plane"

    def intersect(self, o: np.ndarray, D: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n = np.asarray(self.normal, dtype=D.dtype)
        n = n / np.linalg.norm(n)
        denom = D @ n
        num = (np.asarray(self.point, dtype=D.dtype) - o) @ n
        with np.errstate(divide="ignore", invalid="ignore"):
            t = num / denom
        t = np.where((t > 1e-6) & np.isfinite(t), t, np.inf)
        normals = np.broadcast_to(n if num < 0 else -n, D.shape)
        return t, normals

    def albedo_at(self, points: np.ndarray) -> np.ndarray:
        base = np.asarray(self.albedo, dtype=points.dtype)
        if self.checker <= 0:
            return np.broadcast_to(base, points.shape).copy()
        n = np.abs(np.asarray(self.normal, dtype=float))
        axes = [i for i in range(3) if i != int(np.argmax(n))]
        cells = np.floor(points[:, axes] / self.checker).astype(np.int64).sum(axis=1) & 1
        factor = 1.0 + self.checker_contrast * (cells.astype(points.dtype) * 2 - 1)
        return base[None, :] * factor[:, None]


@dataclass(frozen=True)
class Sphere:
    center: tuple[float, float, float]
    radius: float
    albedo: tuple[float, float, float]
    name: str = "sphere"

    def intersect(self, o: np.ndarray, D: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        t = ray_sphere(o, D, np.asarray(self.center, dtype=D.dtype), self.radius)
        with np.errstate(invalid="ignore"):
            p = o + np.where(np.isfinite(t), t, 0)[:, None] * D
            normals = (p - np.asarray(self.center, dtype=D.dtype)) / self.radius
        return t, normals

    def albedo_at(self, points: np.ndarray) -> np.ndarray:
        return np.broadcast_to(np.asarray(self.albedo, dtype=points.dtype), points.shape).copy()


@dataclass(frozen=True)
class Box:
    """Axis-aligned box between corners ``lo`` and ``hi`` (m, world)."""

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]
    albedo: tuple[float, float, float]
    name: str = "box"

    def intersect(self, o: np.ndarray, D: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        lo = np.asarray(self.lo, dtype=D.dtype)
        hi = np.asarray(self.hi, dtype=D.dtype)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / D
            t1 = (lo - o) * inv
            t2 = (hi - o) * inv
        tnear = np.minimum(t1, t2)
        tfar = np.maximum(t1, t2)
        tnear = np.where(np.isnan(tnear), -np.inf, tnear)
        tfar = np.where(np.isnan(tfar), np.inf, tfar)
        t0 = tnear.max(axis=1)
        t1m = tfar.min(axis=1)
        hit = (t1m >= t0) & (t0 > 1e-6)
        t = np.where(hit, t0, np.inf)
        axis = np.argmax(tnear, axis=1)
        normals = np.zeros_like(D)
        rows = np.arange(D.shape[0])
        normals[rows, axis] = -np.sign(D[rows, axis])
        return t, normals

    def albedo_at(self, points: np.ndarray) -> np.ndarray:
        return np.broadcast_to(np.asarray(self.albedo, dtype=points.dtype), points.shape).copy()


def ray_sphere(o: np.ndarray, D: np.ndarray, center: np.ndarray, radius: float) -> np.ndarray:
    """First positive ray parameter ``t`` ``(N,)`` of rays ``o + t D`` (``D`` ``(N, 3)``) hitting
    the sphere (``inf`` for a miss; rays starting inside use the exit point)."""
    oc = o - center
    a = np.einsum("ij,ij->i", D, D)
    b = D @ oc
    c = float(oc @ oc) - radius * radius
    disc = b * b - a * c
    with np.errstate(invalid="ignore"):
        s = np.sqrt(disc)
        t = (-b - s) / a
        t = np.where(t > 1e-9, t, (-b + s) / a)
    return np.where((disc >= 0) & (t > 1e-9), t, np.inf)


Primitive = Plane | Sphere | Box


@dataclass(frozen=True)
class Scene:
    """Static objects (world frame) and the lighting direction.

    ``light_direction``: unit vector from surfaces towards a distant light (world).
    """

    objects: tuple[Primitive, ...]
    light_direction: tuple[float, float, float] = (0.25, -0.55, 0.80)

    def with_objects(self, *extra: Primitive) -> Scene:
        return Scene(self.objects + tuple(extra), self.light_direction)


#: Skin, clothes, room colours (BGR): chosen outside both ball presets.
SKIN = (0.55, 0.63, 0.78)
SHIRT = (0.50, 0.50, 0.52)
TROUSERS = (0.15, 0.14, 0.14)
WALL = (0.70, 0.76, 0.80)
FLOOR = (0.42, 0.44, 0.45)


def thrower(position=(0.0, 4.35, 0.0)) -> tuple[Primitive, ...]:
    """A thrower-shaped body (boxes + a head) standing at ``position`` (m, world), facing -y,
    with the throwing (right, -x) arm forward at shoulder height."""
    x, y, z = position
    return (
        Box((x - 0.20, y - 0.10, z + 0.00), (x - 0.04, y + 0.10, z + 0.85), TROUSERS, "left leg"),
        Box((x + 0.04, y - 0.10, z + 0.00), (x + 0.20, y + 0.10, z + 0.85), TROUSERS, "right leg"),
        Box((x - 0.22, y - 0.12, z + 0.85), (x + 0.22, y + 0.12, z + 1.45), SHIRT, "torso"),
        Sphere((x, y, z + 1.60), 0.11, SKIN, "head"),
        Box((x + 0.22, y - 0.05, z + 0.80), (x + 0.30, y + 0.05, z + 1.42), SHIRT, "left arm"),
        Box((x - 0.30, y - 0.55, z + 1.30), (x - 0.22, y - 0.05, z + 1.40), SHIRT, "right arm"),
        Sphere((x - 0.26, y - 0.60, z + 1.35), 0.05, SKIN, "right hand"),
    )


def default_scene(*, back_wall_y: float = 5.5, thrower_at=(0.0, 4.35, 0.0)) -> Scene:
    """Floor (checkered), back wall and the thrower; no distractors."""
    return Scene((
        Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), FLOOR, checker=0.5, name="floor"),
        Plane((0.0, back_wall_y, 0.0), (0.0, -1.0, 0.0), WALL, name="back wall"),
    ) + thrower(thrower_at))


def distractors(colour: str = "blue") -> tuple[Primitive, ...]:
    """Static objects of the ball's colour: a bigger ball on the floor, a box on the
    floor and a ball-sized but flat-backed patch on the back of a shelf."""
    c = BALL_COLOURS[colour]
    return (
        Sphere((1.25, 3.3, 0.11), 0.11, c, "distractor ball"),
        Box((-1.55, 2.6, 0.0), (-1.30, 2.85, 0.30), c, "distractor box"),
        Sphere((-1.25, 3.2, 1.75), 0.09, c, "distractor lamp"),
    )


def scene_with_distractors(colour: str = "blue") -> Scene:
    return default_scene().with_objects(*distractors(colour))
