"""Velocity control of the arm (SPEC §3.3): inverse maps, speed limiting, integration."""

from ballcatch.control.velocity import (
    METHODS,
    VelocityController,
    ee_speed_bound,
    integrate,
    limit_speed,
)

#: Controllers by name.
CONTROLLERS = {m: (lambda m=m: VelocityController(method=m)) for m in METHODS}

__all__ = ["CONTROLLERS", "METHODS", "VelocityController", "ee_speed_bound", "integrate",
           "limit_speed"]
