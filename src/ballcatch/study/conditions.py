"""What each factor level means: start poses, limit sets, throw grids, simulator configs."""

from __future__ import annotations

from functools import cache

import numpy as np

from ballcatch.estimation import make_estimator
from ballcatch.pipeline import FrameClock, digest
from ballcatch.robot import CYTON_3DOF, CYTON_3DOF_RELAXED, ArmModel, poses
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
    """Start pose ``(3,)`` rad of a pose level (:func:`ballcatch.robot.poses`)."""
    try:
        return np.array(_POSES[name], dtype=float)
    except KeyError:
        raise ValueError(f"unknown pose {name!r}; valid: {', '.join(_POSES)}") from None


#: The start poses of the study's arm by level name (rad).
_POSES: dict[str, np.ndarray] = poses(STUDY_ARM)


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


def drag_of(name: str) -> str | None:
    """The SimConfig ``drag`` of a drag level: None for ``none``, else the ball preset name."""
    return None if name in (None, "none") else str(name)


#: The study's estimator level resolved per condition (:func:`cell_estimator`).
BY_CONDITION = "by-condition"
#: What ``by-condition`` runs when the ball has drag.
DRAG_DEFAULT = "ekf-drag-adapt+gate"


def cell_estimator(estimator: str, noise: float, drag: str = "none") -> str:
    """The registered estimator a cell runs. Any name but :data:`BY_CONDITION` is itself;
    ``by-condition`` is the rule of docs/interception.md: with drag the gated drag-adapting
    EKF (``ekf-drag-adapt+gate``, the drag constant estimated per ball; ``auto``'s batch fit,
    built for millimetre motion capture, catches fewer at camera noise and its 3-sample
    start adds throws it cannot catch); without drag least squares (``ls``) noise-free —
    exact, and first to predict (3 samples) — and under noise the Kalman filter without
    process noise (``kf-q0``: the drag-free model is exact, its recursive update weighs
    every sample, its covariance is meaningful from the first 4-sample fit on)."""
    if estimator != BY_CONDITION:
        return estimator
    if drag not in (None, "none"):
        return DRAG_DEFAULT
    return "ls" if float(noise) == 0.0 else "kf-q0"


def sim_config(strategy: str, timing: str, rate: float, estimator: str = "ls",
               motion: str = "velocity", drag: str = "none") -> SimConfig:
    """The simulator configuration shared by one (strategy, timing, rate, estimator,
    motion, drag) group (``drag`` ``"none"``: the drag-free parabola)."""
    return SimConfig(strategy=strategy, timing=timing,
                     strategy_params=dict(STRATEGY_PARAMS.get(strategy, {})),
                     estimator=estimator, motion=motion, drag=drag_of(drag),
                     clock=FrameClock(float(rate)), arm=STUDY_ARM)


@cache
def min_samples(estimator: str) -> int:
    """Measurements the estimator needs before its first prediction (the smallest over a
    wrapper and the estimator it wraps, or over a bank's candidates — ``auto`` — so the
    delay below stays a lower bound)."""
    est = make_estimator(estimator)
    parts = [est, getattr(est, "inner", None), *getattr(est, "candidates", ())]
    parts += [getattr(e, "inner", None) for e in getattr(est, "candidates", ())]
    counts = [getattr(e, "min_samples", None) for e in parts if e is not None]
    counts = [int(c) for c in counts if c is not None]
    return max(1, min(counts)) if counts else 1


def start_delay(estimator: str, rate: float, physics_step: float = 1e-3) -> float:
    """Perception delay (s): the instant of the frame that completes the estimator's first
    prediction, (min_samples - 1) frames after release, on the simulator's 1 ms frame grid
    (least squares: 2 frames = 0.067 s at 30 Hz, 0.017 s at 120 Hz). Before it no
    prediction exists, so a strategy that acts on predictions cannot have moved the arm."""
    k = min_samples(estimator) - 1
    return FrameClock(float(rate), step=physics_step).frame_time(k)


def cell_meaning(cell, throw_indices: np.ndarray) -> dict:
    """What a cell's levels resolve to, in numbers: the pipeline's canonical config, the
    kinematic world (drag, capture radius, catch rule, ...), the start pose (rad), the
    speed limits (rad/s), the noise level (m) and a digest of its throws (m, m/s).

    Two cells with the same meaning give the same trials; :func:`config_hash` of it is
    what a saved cell file is checked against on ``--resume``. A MuJoCo cell adds its
    physics world's numbers (``physics``).
    """
    cfg = sim_config(cell.strategy, cell.timing, cell.rate,
                     cell_estimator(cell.estimator, cell.noise, cell.drag), cell.motion, cell.drag)
    arm = limit_arm(cell.limits)
    throws = grid_throws(cell.grid)
    idx = np.asarray(throw_indices, dtype=np.int64)
    state = np.concatenate([throws.p0[idx], throws.v[idx]], axis=1)
    drag = None if cfg.drag is None else {k: float(v) if isinstance(v, (int, float)) else str(v)
                                          for k, v in vars(cfg.drag).items()}
    meaning = {
        "pipeline": cfg.pipeline.canonical(),
        "world": {"drag": drag, "capture_radius": cfg.capture_radius,
                  "catch_rule": cfg.catch_rule.value, "t_max": cfg.t_max, "g": cfg.g,
                  "drop_probability": cfg.perception.drop_probability,
                  "noise_kind": cfg.perception.noise_kind},
        "q0": [float(x) for x in pose_q(cell.pose)],
        "max_speed": [float(x) for x in arm.max_speed],
        "noise": float(cell.noise),
        "throws": digest({"state": [float(x) for x in state.ravel()]}),
    }
    if getattr(cell, "world", "kinematic") == "mujoco":
        from ballcatch.physics.host import default_world

        meaning["physics"] = default_world(cfg).canonical()
    return meaning


def config_hash(cell, throw_indices: np.ndarray) -> str:
    """SHA-256 (hex) of :func:`cell_meaning`."""
    return digest(cell_meaning(cell, throw_indices))
