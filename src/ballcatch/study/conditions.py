"""What each factor level means: start poses, limit sets, throw grids, simulator configs."""

from __future__ import annotations

from functools import cache

import numpy as np

from ballcatch.perception.measurement import PerceptionModel
from ballcatch.robot import CYTON_3DOF, CYTON_3DOF_RELAXED, STANDARD_POSE, ArmModel
from ballcatch.robot import manipulability_pose as _manipulability_pose
from ballcatch.sim import SimConfig
from ballcatch.strategies import STUDY_HEIGHT
from ballcatch.throws import GRID_Y_RANGES, ThrowSet, landing_grid

#: Arm whose joint-position limits every study trial uses.
STUDY_ARM: ArmModel = CYTON_3DOF

#: Speed-limit sets by level name (the arm model carrying them).
LIMIT_SETS: dict[str, ArmModel] = {"cyton": CYTON_3DOF, "relaxed": CYTON_3DOF_RELAXED}

#: Keyword parameters each strategy gets in the study.
STRATEGY_PARAMS: dict[str, dict] = {"fixed-height": {"height": STUDY_HEIGHT}}


def pose_q(name: str) -> np.ndarray:
    """Start pose ``(3,)`` rad of a pose level."""
    if name == "standard":
        return np.array(STANDARD_POSE, dtype=float)
    if name == "manipulability":
        return _manipulability_pose(STUDY_ARM)
    raise ValueError(f"unknown pose {name!r}; valid: standard, manipulability")


def limit_arm(name: str) -> ArmModel:
    """The arm model whose ``max_speed`` (and ``max_accel``) a limit level uses."""
    try:
        return LIMIT_SETS[name]
    except KeyError:
        raise ValueError(f"unknown limits {name!r}; valid: {', '.join(LIMIT_SETS)}") from None


@cache
def grid_throws(name: str) -> ThrowSet:
    """The 315-throw landing grid of a level: ``centred`` y in [-1, 1], ``shifted`` [-0.7, 1.3]."""
    try:
        return landing_grid(GRID_Y_RANGES[name])
    except KeyError:
        raise ValueError(f"unknown grid {name!r}; valid: {', '.join(GRID_Y_RANGES)}") from None


def sim_config(strategy: str, timing: str, rate: float) -> SimConfig:
    """The simulator configuration shared by one (strategy, timing, rate) group."""
    return SimConfig(strategy=strategy, timing=timing,
                     strategy_params=dict(STRATEGY_PARAMS.get(strategy, {})),
                     perception=PerceptionModel(rate=float(rate)), arm=STUDY_ARM)
