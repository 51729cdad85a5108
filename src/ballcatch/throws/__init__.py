"""Thrown-ball models and throw sets (SPEC §4)."""

from ballcatch.throws.grid import (
    GRID_Y_RANGES,
    ThrowSet,
    landing_grid,
    random_throws,
    single_throw,
    throw_to,
)
from ballcatch.throws.projectile import (
    G,
    angles_from_velocity,
    position,
    time_at_height,
    velocity,
    velocity_from_angles,
    velocity_to_land,
)

__all__ = [
    "G", "GRID_Y_RANGES", "ThrowSet", "angles_from_velocity", "landing_grid", "position",
    "random_throws", "single_throw", "throw_to", "time_at_height", "velocity",
    "velocity_from_angles", "velocity_to_land",
]
