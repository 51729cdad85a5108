"""Simulate a group of cells in one ``simulate_batch`` call and split the result per cell.

This is the unit of work every engine runs (in-process, in a worker process,
or as a Ray task): a :class:`GroupTask` is small and picklable, and
:func:`run_group` is a pure function of it.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ballcatch.sim import BatchResult, CatchRule, TrialBatch, TrialRecord, simulate_batch
from ballcatch.study.conditions import grid_throws, limit_arm, pose_q, sim_config
from ballcatch.study.design import GRID_THROWS, Cell, trial_seeds

#: Rough per-trial cost of a motion relative to batched velocity control: the joint
#: planners run a Python loop per trial (~40-140 ms each).
MOTION_COST: dict[str, float] = {"velocity": 1.0, "quintic": 10.0, "trapezoid": 20.0,
                                 "ruckig": 60.0}
#: Largest task (trials) for a motion whose cost exceeds 1: such groups are split cell by
#: cell so the local engine's workers share them.
SLOW_TASK_TRIALS = 1

_MAPPED: tuple[str, ...] = (
    "caught", "catch_time", "min_distance", "min_distance_time", "action_count", "catch_rule",
    "caught_continuous", "caught_frame", "min_distance_continuous", "min_distance_frame",
    "frames", "rejected_measurements", "end_time", "final_q1", "final_q2", "final_q3",
    "catch_time_frame", "min_distance_frame_time", "peak_joint_speed",
)
#: Further TrialRecord fields, copied from the BatchResult array of the same name.
_COPIED: tuple[str, ...] = tuple(
    f.name for f in fields(TrialRecord)
    if f.name not in ("logs", "seed", "final_q") and f.name not in _MAPPED)
#: Record columns of the trial table, in order (see :func:`record_columns`).
RECORD_COLUMNS: tuple[str, ...] = _MAPPED + _COPIED


@dataclass(frozen=True)
class GroupTask:
    """Cells sharing (strategy, timing, rate, estimator, motion, drag), simulated together.

    ``throws``: indices into the 315-throw grid (None: all); ``seed``: the study seed.
    """

    strategy: str
    timing: str
    rate: float
    cells: tuple[Cell, ...]
    seed: int
    throws: tuple[int, ...] | None = None
    estimator: str = "ls"
    motion: str = "velocity"
    drag: str = "none"

    @property
    def cost(self) -> float:
        """Relative run time (for scheduling): trials x rate x the motion's per-trial cost."""
        return self.n_trials * self.rate * MOTION_COST.get(self.motion, 1.0)

    @property
    def throw_indices(self) -> np.ndarray:
        return np.arange(GRID_THROWS) if self.throws is None else np.array(self.throws)

    @property
    def n_trials(self) -> int:
        return len(self.cells) * len(self.throw_indices)


def cell_batch(cell: Cell, throw_indices: np.ndarray, study_seed: int) -> TrialBatch:
    """The per-trial inputs of one cell: its grid's throws, pose, limits, noise and seeds."""
    throws = grid_throws(cell.grid)
    n = len(throw_indices)
    return TrialBatch(
        p0=throws.p0[throw_indices], v=throws.v[throw_indices],
        q0=np.broadcast_to(pose_q(cell.pose), (n, 3)),
        max_speed=np.broadcast_to(limit_arm(cell.limits).max_speed, (n, 3)),
        noise=np.full(n, cell.noise),
        seed=trial_seeds(study_seed, cell.cell_id, throw_indices),
    )


def record_columns(result: BatchResult) -> dict[str, np.ndarray]:
    """The per-trial record as columns, mirroring :func:`ballcatch.sim.record` field by field.

    Values that a :class:`~ballcatch.sim.TrialRecord` gives as None or inf
    (catch time when not caught, the continuous distance under the frame rule)
    are NaN here and become nulls in the tables.
    """
    n = len(result)
    cont = result.catch_rule == CatchRule.CONTINUOUS
    nan = np.full(n, np.nan)
    return {
        "caught": result.caught.astype(bool),
        "catch_time": np.where(result.caught, result.catch_time, np.nan),
        "min_distance": result.min_distance.astype(float),
        "min_distance_time": result.min_distance_time.astype(float),
        "action_count": result.action_count.astype(np.int64),
        "catch_rule": np.full(n, result.catch_rule.value, dtype=object),
        "caught_continuous": result.caught_continuous.astype(bool),
        "caught_frame": result.caught_frame.astype(bool),
        "min_distance_continuous": result.min_distance.astype(float) if cont else nan,
        "min_distance_frame": result.min_distance_frame.astype(float),
        "frames": result.frames.astype(np.int64),
        "rejected_measurements": result.rejected_measurements.astype(np.int64),
        "end_time": result.end_time.astype(float),
        "final_q1": result.final_q[:, 0].astype(float),
        "final_q2": result.final_q[:, 1].astype(float),
        "final_q3": result.final_q[:, 2].astype(float),
        "catch_time_frame": np.where(result.caught_frame, result.catch_time_frame, np.nan),
        "min_distance_frame_time": result.min_distance_frame_time.astype(float),
        "peak_joint_speed": result.peak_joint_speed.astype(float),
        # Fields added to TrialRecord later (e.g. peak joint accel/jerk) come along as is.
        **{name: np.asarray(getattr(result, name)) for name in _COPIED},
    }


def run_group(task: GroupTask) -> list[tuple[int, dict[str, np.ndarray]]]:
    """Simulate every trial of ``task`` in one batch; ``[(cell_id, columns), ...]`` in cell order.

    Columns: ``throw_index``, ``seed`` and :data:`RECORD_COLUMNS`.
    """
    idx = task.throw_indices
    batches = [cell_batch(c, idx, task.seed) for c in task.cells]
    batch = TrialBatch.concat(batches)
    cfg = sim_config(task.strategy, task.timing, task.rate, task.estimator, task.motion, task.drag)
    result = simulate_batch(cfg, batch)
    cols = record_columns(result)
    out = []
    n = len(idx)
    for j, (cell, b) in enumerate(zip(task.cells, batches, strict=True)):
        sl = slice(j * n, (j + 1) * n)
        part = {"throw_index": idx.astype(np.int32), "seed": b.seed.astype(np.uint64)}
        part.update({k: v[sl] for k, v in cols.items()})
        out.append((cell.cell_id, part))
    return out


def make_tasks(cells: list[Cell], study_seed: int, throws: tuple[int, ...] | None,
               max_trials: int | None = None) -> list[GroupTask]:
    """Tasks for ``cells``: one per (strategy, timing, rate, estimator, motion, drag) group,
    split so that no task exceeds ``max_trials`` trials (None: whole groups). Groups of a
    slow motion (per-trial planner loops) are always split into one-cell tasks so several
    workers share them. Largest (slowest) tasks first."""
    groups: dict[tuple, list[Cell]] = {}
    for c in sorted(cells, key=lambda c: c.cell_id):
        groups.setdefault(c.group, []).append(c)
    n_throws = GRID_THROWS if throws is None else len(throws)
    tasks = []
    for (strategy, timing, rate, estimator, motion, drag), members in groups.items():
        limit = max_trials
        if MOTION_COST.get(motion, 1.0) > 1.0:
            limit = SLOW_TASK_TRIALS if limit is None else min(limit, SLOW_TASK_TRIALS)
        per = None if limit is None else max(1, limit // n_throws)
        chunks = [members] if per is None else [members[i:i + per]
                                                 for i in range(0, len(members), per)]
        tasks.extend(GroupTask(strategy, timing, rate, tuple(ch), study_seed, throws,
                               estimator, motion, drag) for ch in chunks)
    # 120 Hz costs about twice 30 Hz per trial, planners far more: the big ones first.
    tasks.sort(key=lambda t: -t.cost)
    return tasks
