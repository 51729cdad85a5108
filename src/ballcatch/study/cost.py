"""Expected run time of a study task: the progress bar's ETA and the tasks' schedule.

Measured per trial on this project's 2-core machine, idle (2026-12-18; cells at noise
0.01 m, standard pose, Cyton limits; ``simulate_batch`` over the 315 throws for velocity
control, 5-21 trials for the planners and MuJoCo), in ms:

- velocity control: ``BASE_MS + (per_hz(strategy) + per_hz(estimator)) x rate``;
  strategies: closest-point and the others 0.0048 ms/Hz, ``time-aware`` 0.046 (it searches
  the predicted path every frame), ``uncertain`` 0.60 (16 sampled paths more); estimators:
  the least-squares and Kalman fits nothing extra, the drag EKFs 0.020 ms/Hz, ``batch-drag``
  0.53 and ``auto`` 0.59 (its bank includes the batch fit). Drag on the true ball adds about
  0.7 ms (its RK4 table). E.g. closest-point/kf 0.21 ms at 30 Hz, 0.64 at 120 Hz;
  time-aware 1.4 / 5.5; uncertain 17 / 72; closest-point/auto 18 / 72;
- joint planners run a Python loop per trial at 1 ms: trapezoid about 41 ms, ruckig 12 ms,
  quintic 330 ms (it re-solves the boundary problem every step);
- the MuJoCo world steps each trial at 1 ms: about 19 ms a trial more.

Only ratios matter (remaining expected time / observed rate; largest tasks first); the
absolute values are what one trial took on the machine above. Before 2026-12-18 the model
had no entry for ``uncertain`` or the estimators, so a compare-preset ETA was off by
several times while the uncertain cells ran.
"""

from __future__ import annotations

#: ms per trial and camera Hz, by strategy (default: DEFAULT_PER_HZ).
PER_HZ: dict[str, float] = {"time-aware": 0.046, "uncertain": 0.60}
DEFAULT_PER_HZ = 0.0048
#: Extra ms per trial and camera Hz of an estimator (default 0: the linear fits).
ESTIMATOR_PER_HZ: dict[str, float] = {"batch-drag": 0.53, "auto": 0.59}
#: Extra ms per trial and camera Hz of the drag EKFs (every estimator named ekf-drag*).
EKF_PER_HZ = 0.020
BASE_MS = 0.07
DRAG_MS = 0.7
#: ms per trial of a joint planner's 1 ms loop (unknown motions: 100).
PLANNER_MS: dict[str, float] = {"velocity": 0.0, "trapezoid": 41.0, "ruckig": 12.0,
                                "quintic": 330.0}
#: ms per trial a world adds to the kinematic one.
WORLD_MS: dict[str, float] = {"kinematic": 0.0, "mujoco": 19.0}


def estimator_per_hz(estimator: str) -> float:
    """Extra ms per trial and Hz of ``estimator`` (a registered name)."""
    if estimator in ESTIMATOR_PER_HZ:
        return ESTIMATOR_PER_HZ[estimator]
    return EKF_PER_HZ if estimator.startswith("ekf-drag") else 0.0


def trial_ms(strategy: str, rate: float, motion: str = "velocity", drag: str = "none",
             estimator: str = "ls", world: str = "kinematic") -> float:
    """Expected ms for one trial of a cell with these levels."""
    ms = (PER_HZ.get(strategy, DEFAULT_PER_HZ) + estimator_per_hz(estimator)) * float(rate)
    ms += BASE_MS
    if drag not in (None, "none"):
        ms += DRAG_MS
    return ms + PLANNER_MS.get(motion, 100.0) + WORLD_MS.get(world, 0.0)


def task_ms(task) -> float:
    """Expected ms for a :class:`~ballcatch.study.execute.GroupTask`."""
    return task.n_trials * trial_ms(task.strategy, task.rate, task.motion, task.drag,
                                    task.estimator, task.world)
