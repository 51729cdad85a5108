"""Throw sets (SPEC §4): the study's 15 x 21 landing grid and seeded random sets."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ballcatch.throws.projectile import (
    G,
    angles_from_velocity,
    velocity_from_angles,
    velocity_to_land,
)

#: The two y ranges (m) of the study's landing grid.
GRID_Y_RANGES: dict[str, tuple[float, float]] = {"centred": (-1.0, 1.0), "shifted": (-0.7, 1.3)}
DEFAULT_START = (0.0, 4.0, 0.0)
#: Largest |landing y| (m) a grid may ask for: 100 m in the 1 s flight is ~100 m/s already;
#: far beyond, the release speeds overflow (inf km/s in the ranges, null in JSON).
MAX_LANDING_Y = 100.0


def _frozen(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class ThrowSet:
    """N throws: release positions and velocities, world frame.

    ``p0`` ``(N, 3)`` m; ``v`` ``(N, 3)`` m/s (world vectors, see
    :mod:`ballcatch.throws.projectile`); ``landing`` ``(N, 3)`` m where known
    (grids), else NaN-free zeros with ``has_landing`` False; ``grid_index``
    ``(N, 2)`` (ix, iy) for grids, -1 otherwise.
    """

    p0: np.ndarray
    v: np.ndarray
    name: str = "throws"
    landing: np.ndarray | None = None
    grid_index: np.ndarray | None = None
    flight_time: float | None = None
    g: float = G
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        p0, v = _frozen(self.p0), _frozen(self.v)
        if p0.ndim != 2 or p0.shape[1] != 3 or v.shape != p0.shape:
            raise ValueError(f"ThrowSet needs p0 and v of shape (N, 3), got {p0.shape}, {v.shape}")
        if not (np.all(np.isfinite(p0)) and np.all(np.isfinite(v))):
            raise ValueError("ThrowSet: release positions and velocities must be finite")
        object.__setattr__(self, "p0", p0)
        object.__setattr__(self, "v", v)
        if self.landing is not None:
            object.__setattr__(self, "landing", _frozen(self.landing))
        if self.grid_index is not None:
            gi = np.array(self.grid_index, dtype=int)
            gi.setflags(write=False)
            object.__setattr__(self, "grid_index", gi)

    def __len__(self) -> int:
        return self.p0.shape[0]

    def angles(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(v0 (N,) m/s, theta (N,) rad, phi (N,) rad)."""
        return angles_from_velocity(self.v)

    def ranges(self) -> dict:
        """Min/max of phi and theta (deg) and v0 (m/s) over the set (SPEC §4)."""
        v0, theta, phi = self.angles()
        return {
            "count": len(self),
            "phi_deg": [float(np.degrees(phi.min())), float(np.degrees(phi.max()))],
            "theta_deg": [float(np.degrees(theta.min())), float(np.degrees(theta.max()))],
            "v0_m_s": [float(v0.min()), float(v0.max())],
        }

    def subset(self, index) -> ThrowSet:
        index = np.asarray(index)
        return ThrowSet(
            self.p0[index], self.v[index], name=self.name,
            landing=None if self.landing is None else self.landing[index],
            grid_index=None if self.grid_index is None else self.grid_index[index],
            flight_time=self.flight_time, g=self.g, meta=dict(self.meta),
        )


def landing_grid(
    y_range: tuple[float, float] = GRID_Y_RANGES["centred"],
    *,
    x_range: tuple[float, float] = (-0.7, 0.7),
    nx: int = 15,
    ny: int = 21,
    start: tuple[float, float, float] = DEFAULT_START,
    flight_time: float = 1.0,
    g: float = G,
) -> ThrowSet:
    """The study's throw set: landing points on an ``nx`` x ``ny`` grid at z = 0.

    Throws are ordered x-major: throw ``i`` lands at ``(xs[i // ny], ys[i % ny])``.
    """
    lo, hi = map(float, y_range)
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
        raise ValueError(f"y range must be two finite numbers LO < HI, got {y_range!r}")
    if max(abs(lo), abs(hi)) > MAX_LANDING_Y:
        raise ValueError(f"y range must lie within ±{MAX_LANDING_Y:g} m of the robot, got "
                         f"{lo:g} {hi:g}")
    if nx < 1 or ny < 1:
        raise ValueError("grid sizes must be positive")
    xs = np.linspace(x_range[0], x_range[1], nx)
    ys = np.linspace(lo, hi, ny)
    ix, iy = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    ix, iy = ix.ravel(), iy.ravel()
    landing = np.stack((xs[ix], ys[iy], np.zeros(ix.size)), axis=-1)
    p0 = np.broadcast_to(np.asarray(start, dtype=float), landing.shape)
    v = velocity_to_land(p0, landing, flight_time, g)
    return ThrowSet(p0, v, name=f"grid y[{lo:g},{hi:g}]", landing=landing,
                    grid_index=np.stack((ix, iy), axis=-1), flight_time=flight_time, g=g,
                    meta={"y_range": (lo, hi), "x_range": tuple(x_range), "nx": nx, "ny": ny})


def random_throws(
    n: int,
    rng: np.random.Generator,
    *,
    v0_range: tuple[float, float] = (4.0, 7.0),
    theta_range_deg: tuple[float, float] = (20.0, 50.0),
    phi_range_deg: tuple[float, float] = (80.0, 100.0),
    start: tuple[float, float, float] = DEFAULT_START,
    start_jitter: float = 0.0,
    g: float = G,
) -> ThrowSet:
    """``n`` seeded random throws with uniform speed, elevation and heading.

    ``start_jitter`` (m) adds a uniform offset in [-j, j] to each release coordinate.
    """
    if n < 0:
        raise ValueError(f"number of throws must be >= 0, got {n}")
    v0 = rng.uniform(*v0_range, n)
    theta = np.radians(rng.uniform(*theta_range_deg, n))
    phi = np.radians(rng.uniform(*phi_range_deg, n))
    p0 = np.asarray(start, dtype=float) + rng.uniform(-start_jitter, start_jitter, (n, 3))
    return ThrowSet(p0, velocity_from_angles(v0, theta, phi), name=f"random n={n}", g=g,
                    meta={"v0_range": v0_range, "theta_range_deg": theta_range_deg,
                          "phi_range_deg": phi_range_deg})


def single_throw(v0: float, theta: float, phi: float,
                 start: tuple[float, float, float] = DEFAULT_START, g: float = G) -> ThrowSet:
    """One throw from speed (m/s), elevation and heading (rad)."""
    if not (np.isfinite(v0) and v0 > 0):
        raise ValueError(f"v0 must be a positive speed in m/s, got {v0!r}")
    return ThrowSet(np.asarray([start], dtype=float), velocity_from_angles([v0], [theta], [phi]),
                    name="throw", g=g)


def throw_to(landing_xy: tuple[float, float], flight_time: float = 1.0,
             start: tuple[float, float, float] = DEFAULT_START, g: float = G) -> ThrowSet:
    """One throw landing at (x, y, 0) after ``flight_time`` s."""
    landing = np.array([[landing_xy[0], landing_xy[1], 0.0]])
    p0 = np.asarray([start], dtype=float)
    return ThrowSet(p0, velocity_to_land(p0, landing, flight_time, g), name="throw",
                    landing=landing, flight_time=flight_time, g=g)
