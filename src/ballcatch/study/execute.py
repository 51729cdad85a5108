"""Simulate a group of cells in one ``simulate_batch`` call and split the result per cell.

This is the unit of work every engine runs (in-process, in a worker process,
or as a Ray task): a :class:`GroupTask` is small and picklable, and
:func:`run_group` is a pure function of it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ballcatch.physics.columns import empty_columns
from ballcatch.sim import RECORD_COLUMNS, TrialBatch, simulate_batch, trial_columns
from ballcatch.study.conditions import cell_estimator, grid_throws, limit_arm, pose_q, sim_config
from ballcatch.study.cost import PLANNER_MS, task_ms
from ballcatch.study.design import GRID_THROWS, Cell, trial_seeds

#: Largest task (trials) for a joint planner (a Python loop per trial): such groups are
#: split cell by cell so the local engine's workers share them.
SLOW_TASK_TRIALS = 1

@dataclass(frozen=True)
class GroupTask:
    """Cells sharing (strategy, timing, rate, estimator, motion, drag, world), simulated together.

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
    world: str = "kinematic"

    @property
    def cost(self) -> float:
        """Expected run time (ms), for scheduling and the ETA (:mod:`ballcatch.study.cost`)."""
        return task_ms(self)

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
        seed=trial_seeds(study_seed, cell.seed_id, throw_indices),
    )


def _kinematic_columns(config, batch: TrialBatch) -> dict[str, np.ndarray]:
    return {**trial_columns(simulate_batch(config, batch), batch.seed),
            **empty_columns(len(batch))}


def _mujoco_columns(config, batch: TrialBatch) -> dict[str, np.ndarray]:
    from ballcatch.physics.columns import physics_columns, record_columns
    from ballcatch.physics.host import simulate_physics

    res = simulate_physics(config, batch)
    return {**record_columns(res, batch.seed, batch.max_speed), **physics_columns(res)}


#: How each level of the world factor turns (SimConfig, TrialBatch) into trial columns.
WORLD_HOSTS = {"kinematic": _kinematic_columns, "mujoco": _mujoco_columns}


def run_group(task: GroupTask) -> list[tuple[int, dict[str, np.ndarray]]]:
    """Simulate every trial of ``task`` in one batch; ``[(cell_id, columns), ...]`` in cell order.

    Columns: ``throw_index``, the record's (:data:`ballcatch.sim.RECORD_COLUMNS`, which
    include ``seed``) and the physics ones (:data:`ballcatch.physics.columns.PHYSICS_COLUMNS`,
    NaN in the kinematic world), from the task's world host (:data:`WORLD_HOSTS`).
    """
    idx = task.throw_indices
    batches = [cell_batch(c, idx, task.seed) for c in task.cells]
    batch = TrialBatch.concat(batches)
    cfg = sim_config(task.strategy, task.timing, task.rate, task.estimator, task.motion, task.drag)
    cols = WORLD_HOSTS[task.world](cfg, batch)
    out = []
    n = len(idx)
    for j, cell in enumerate(task.cells):
        sl = slice(j * n, (j + 1) * n)
        part = {"throw_index": idx.astype(np.int32)}
        part.update({k: v[sl] for k, v in cols.items()})
        out.append((cell.cell_id, part))
    return out


def make_tasks(cells: list[Cell], study_seed: int, throws: tuple[int, ...] | None,
               max_trials: int | None = None) -> list[GroupTask]:
    """Tasks for ``cells``: one per (strategy, timing, rate, estimator, motion, drag, world) group,
    split so that no task exceeds ``max_trials`` trials (None: whole groups). Groups of a
    slow motion (per-trial planner loops) are always split into one-cell tasks so several
    workers share them. Largest (slowest) tasks first."""
    groups: dict[tuple, list[Cell]] = {}
    for c in sorted(cells, key=lambda c: c.order):
        # the estimator the cell runs (a by-condition level resolves per noise and drag)
        key = (*c.group[:3], cell_estimator(c.estimator, c.noise, c.drag), *c.group[4:])
        groups.setdefault(key, []).append(c)
    n_throws = GRID_THROWS if throws is None else len(throws)
    tasks = []
    for (strategy, timing, rate, estimator, motion, drag, world), members in groups.items():
        limit = max_trials
        if PLANNER_MS.get(motion, 100.0) > 0.0:
            limit = SLOW_TASK_TRIALS if limit is None else min(limit, SLOW_TASK_TRIALS)
        per = None if limit is None else max(1, limit // n_throws)
        chunks = [members] if per is None else [members[i:i + per]
                                                 for i in range(0, len(members), per)]
        tasks.extend(GroupTask(strategy, timing, rate, tuple(ch), study_seed, throws,
                               estimator, motion, drag, world) for ch in chunks)
    # the expected slowest first (uncertain, the batch fits, planners and MuJoCo above all)
    tasks.sort(key=lambda t: -t.cost)
    return tasks


__all__ = ["RECORD_COLUMNS", "SLOW_TASK_TRIALS", "GroupTask", "cell_batch",
           "make_tasks", "run_group"]
