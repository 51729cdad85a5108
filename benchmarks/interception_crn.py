"""Catch counts of several strategies on common random numbers (docs/interception.md).

A study cell's noise seeds derive from its condition only (rate, noise, grid, drag:
``design.CONDITION_FACTORS``), so every strategy and estimator of one condition sees the
same draws. This script runs the study's cells restricted to their delay-feasible throws
(the only ones that count) over several study seeds and prints caught / delay-feasible::

    PYTHONPATH=src python3 benchmarks/interception_crn.py --strategies uncertain,time-aware \\
        --estimator kf-q0 --seeds 0,1,2,3 --noise 0.01,0.025

Its counts are those of the study's cells (same seeds, same trials). Not a test: it
prints, it asserts nothing.
"""

from __future__ import annotations

import argparse

import numpy as np

from ballcatch.sim import simulate_batch
from ballcatch.study.conditions import STUDY_ARM, grid_throws, limit_arm, pose_q, sim_config
from ballcatch.study.conditions import start_delay as delay_of
from ballcatch.study.design import Cell, cell_id
from ballcatch.study.execute import cell_batch
from ballcatch.study.feasibility import feasibility


def delay_feasible(estimator: str, rate: float, drag: str,
                   start_delay: float | None = None) -> np.ndarray:
    """Indices of the centred grid's throws feasible with the estimator's perception delay
    (or with the arm leaving the standard pose only at ``start_delay`` s)."""
    th = grid_throws("centred")
    cfg = sim_config("time-aware", "at-once", rate, estimator, drag=drag)
    delay = delay_of(estimator, rate) if start_delay is None else start_delay
    f = feasibility(STUDY_ARM, th.p0, th.v, pose_q("standard")[None],
                    limit_arm("cyton").max_speed[None], config=cfg, start_delay=delay)
    return np.flatnonzero(f.feasible[:, 0])


def cell_inputs(strategy: str, estimator: str, rate: float, noise: float, drag: str,
                study_seed: int):
    """The study cell's (SimConfig, TrialBatch of its delay-feasible throws) for one
    condition: at-once timing, standard pose, Cyton limits, centred grid, velocity motion."""
    levels = dict(strategy=strategy, timing="at-once", rate=rate, noise=noise, pose="standard",
                  limits="cyton", grid="centred", estimator=estimator, motion="velocity",
                  drag=drag)
    idx = delay_feasible(estimator, rate, drag)
    return (sim_config(strategy, "at-once", rate, estimator, drag=drag),
            cell_batch(Cell(cell_id(levels), **levels), idx, study_seed))


def caught(strategy: str, estimator: str, rate: float, noise: float, drag: str,
           study_seed: int) -> tuple[int, int]:
    cfg, batch = cell_inputs(strategy, estimator, rate, noise, drag, study_seed)
    res = simulate_batch(cfg, batch)
    return int(np.sum(res.caught)), len(batch)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--strategies", default="uncertain,time-aware")
    ap.add_argument("--estimator", default="kf")
    ap.add_argument("--rates", default="30,120")
    ap.add_argument("--noise", default="0.01,0.025")
    ap.add_argument("--drag", default="none")
    ap.add_argument("--seeds", default="0,1,2,3")
    a = ap.parse_args()
    for rate in (float(r) for r in a.rates.split(",")):
        for noise in (float(n) for n in a.noise.split(",")):
            for s in a.strategies.split(","):
                counts = [caught(s, a.estimator, rate, noise, a.drag, int(seed))
                          for seed in a.seeds.split(",")]
                c, f = sum(x for x, _ in counts), sum(y for _, y in counts)
                per = ", ".join(str(x) for x, _ in counts)
                print(f"{rate:g} Hz sigma={noise:g} {s}/{a.estimator}: {c}/{f} "
                      f"({100 * c / f:.1f} %) per seed {per}", flush=True)


if __name__ == "__main__":
    main()
