"""The study over a recorded throw set, read against what each flight allows.

``ballcatch throws study`` runs every flight of an imported set
(:class:`~ballcatch.throws.recorded.RecordedFlights`, placed by
:func:`ballcatch.sim.recorded.recorded_trial`) under each (strategy, timing, estimator),
one trial per flight (each flight has its own camera rate and drag). Recorded flights are
short and the arm slow, so a count of catches says little alone: beside it this module
applies the study's kinematic feasibility bound (:func:`~ballcatch.study.feasibility.feasibility`,
the exact minimum distance over the joint box reachable at every 1 ms step) to each
flight's true ball (its placed drag fit, as the simulator integrates it):

* ``feasible``: some motion within the Cyton's limits, leaving the start pose at the
  first sample, brings the end effector within the capture radius of the ball;
* ``feasible_delayed``: the same, leaving only at the frame that delivers the estimator's
  first prediction (its ``min_samples``-th sample, delivered at the first simulator frame
  at or after the sample's own time; never, for a flight with fewer samples) — before it
  a strategy that acts on predictions cannot have moved.

A strategy cannot catch a flight its delayed bound calls infeasible (``caught_infeasible``
counts any that it did: a bug in one of the two; tested to be 0).

No information bound is given for replayed flights: the replay's true ball *is* the fit of
the recorded samples, so the residuals are not noise about an independent truth (a fit of
all samples recovers the truth exactly) and a bound that treats them as Gaussian noise is
not a bound there (a prototype on the shared bags gave 1.2 expected catches where
time-aware with ``auto`` caught 2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ballcatch.pipeline import FrameClock
from ballcatch.robot import CYTON_3DOF, poses
from ballcatch.sim.config import SimConfig
from ballcatch.sim.recorded import RecordedTrial, recorded_trial
from ballcatch.sim.trial import simulate_trial
from ballcatch.study.conditions import min_samples
from ballcatch.study.feasibility import feasibility
from ballcatch.throws.recorded import RecordedFlights


@dataclass(frozen=True)
class ReplayOutcome:
    """One (strategy, timing, estimator) over a throw set: flights caught, flights feasible
    from the first sample and from the estimator's first prediction, catches of flights
    the delayed bound calls infeasible (0), and the median and max closest approach (m) of
    the ball to the end effector. ``caught`` ``(F,)``: per flight."""

    strategy: str
    timing: str
    estimator: str
    n_flights: int
    n_caught: int
    n_feasible: int
    n_feasible_delayed: int
    caught_infeasible: int
    median_distance: float
    max_distance: float
    caught: tuple[bool, ...]


def trial_config(trial: RecordedTrial, strategy: str = "closest-point", timing: str = "at-once",
                 estimator: str = "ls") -> SimConfig:
    """The simulator configuration of a placed flight: its own camera rate and drag."""
    return SimConfig(strategy=strategy, timing=timing, estimator=estimator,
                     clock=FrameClock(trial.rate), drag=trial.ball)


def first_prediction_time(trial: RecordedTrial, estimator: str) -> float:
    """The frame instant (s, trial time) that delivers the estimator's ``min_samples``-th
    sample of this flight; inf when the flight has fewer samples."""
    k = min_samples(estimator)
    if k > trial.tau.size:
        return float("inf")
    clock = FrameClock(trial.rate)
    n = clock.n_frames(float(trial.tau[k - 1]) + 2.0 / trial.rate)
    frames = clock.frame_steps(n + 1) * clock.step
    return float(frames[np.searchsorted(frames, trial.tau[k - 1] - 1e-9)])


def flight_feasible(trial: RecordedTrial, q0: np.ndarray, start_delay: float = 0.0) -> bool:
    """Whether any motion within the Cyton's speed and joint limits, leaving ``q0`` ``(3,)``
    rad at ``start_delay`` s (trial time), brings the end effector within the capture radius
    of the flight's true ball before it lands (False for an infinite delay)."""
    if not np.isfinite(start_delay):
        return False
    arm = CYTON_3DOF
    f = feasibility(arm, trial.p0[None], trial.v0[None], np.asarray(q0, float)[None],
                    arm.max_speed[None], config=trial_config(trial), start_delay=start_delay)
    return bool(f.feasible[0, 0])


def replay_study(flights: RecordedFlights, conditions, *, pose: str = "standard",
                 noise: float = 0.0, seed: int = 0) -> list[ReplayOutcome]:
    """Every flight of a throw set through the simulator under each of ``conditions``
    (tuples (strategy, timing, estimator)), from ``pose``; one trial per flight, with the
    flight's feasibility (module docstring). ``noise`` (m): extra Gaussian noise on the
    recorded samples (flight i's draws seeded ``seed + i``)."""
    if len(flights) == 0:
        raise ValueError("the throw set holds no flights")
    trials = [recorded_trial(flights, i) for i in range(len(flights))]
    q0 = poses(CYTON_3DOF)[pose]
    feasible = np.array([flight_feasible(tr, q0) for tr in trials], dtype=bool)
    delayed: dict[str, np.ndarray] = {}
    out = []
    for strategy, timing, estimator in conditions:
        if estimator not in delayed:
            starts = [first_prediction_time(tr, estimator) for tr in trials]
            delayed[estimator] = np.array(
                [feasible[i] and flight_feasible(tr, q0, starts[i])
                 for i, tr in enumerate(trials)], dtype=bool)
        caught, dist = [], []
        for i, tr in enumerate(trials):
            rec = simulate_trial(trial_config(tr, strategy, timing, estimator), tr.p0, tr.v0,
                                 q0=q0, log=False, measurements=tr.measurements(noise, seed + i))
            caught.append(bool(rec.caught))
            dist.append(rec.min_distance)
        c = np.array(caught, dtype=bool)
        d_ok = delayed[estimator]
        out.append(ReplayOutcome(strategy, timing, estimator, len(trials), int(c.sum()),
                                 int(feasible.sum()), int(d_ok.sum()), int(np.sum(c & ~d_ok)),
                                 float(np.median(dist)), float(np.max(dist)), tuple(caught)))
    return out
