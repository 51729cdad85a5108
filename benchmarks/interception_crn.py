"""Catch counts of several strategies on common random numbers (docs/interception.md).

A study cell's noise seeds derive from its condition only (rate, noise, grid, drag:
``design.CONDITION_FACTORS``), so every strategy and estimator of one condition sees the
same draws. This script runs the study's cells restricted to their delay-feasible throws
(the only ones that count) over several study seeds and prints caught / delay-feasible::

    PYTHONPATH=src python3 benchmarks/interception_crn.py --strategies uncertain,time-aware \\
        --estimator kf-q0 --seeds 0,1,2,3 --noise 0.01,0.025

Its counts are those of the study's cells (same seeds, same trials). Beside the total it
prints the mean per seed with a 95 % confidence interval over the seeds (Student t), and
for every strategy after the first the paired difference from the first (same draws, so
its interval is much narrower than either count's): one seed's count varies by several
catches from seed to seed (120 Hz, sigma = 0.025: sd 4.8 over 16 seeds), so a change worth
one or two catches needs the paired interval over many seeds. ``--jobs 2`` runs seeds in
parallel processes. Not a test: it prints, it asserts nothing.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from functools import partial

import numpy as np
from scipy import stats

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


def interval(x: np.ndarray) -> str:
    """Mean ± the half-width of its 95 % Student-t interval over the seeds."""
    if x.size < 2:
        return f"{x.mean():.1f}"
    half = stats.t.ppf(0.975, x.size - 1) * x.std(ddof=1) / np.sqrt(x.size)
    return f"{x.mean():.1f} ± {half:.1f}"


def count_line(label: str, c: np.ndarray, f: int) -> str:
    """One printed row: caught ``c`` ``(seeds,)`` of ``f`` delay-feasible throws per seed."""
    return (f"{label}: {c.sum()}/{f * c.size} ({100 * c.sum() / (f * c.size):.1f} %) per seed "
            f"{', '.join(str(x) for x in c)}; mean {interval(c)} of {f}")


def condition_parser(description: str) -> argparse.ArgumentParser:
    """The options every catch-count script shares: rates, noise levels, seeds, jobs."""
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--rates", default="30,120")
    ap.add_argument("--noise", default="0.01,0.025")
    ap.add_argument("--seeds", default="0,1,2,3")
    ap.add_argument("--jobs", type=int, default=1, help="processes (seeds run in parallel)")
    return ap


def parse_conditions(ap: argparse.ArgumentParser) -> argparse.Namespace:
    a = ap.parse_args()
    if a.jobs < 1:
        ap.error(f"--jobs must be >= 1, got {a.jobs}")
    return a


def seed_counts(pool, strategy: str, a, rate: float, noise: float) -> tuple[np.ndarray, int]:
    """Caught per seed ``(seeds,)`` and the delay-feasible count of one seed."""
    run = partial(caught, strategy, a.estimator, rate, noise, a.drag)
    counts = list(pool.map(run, [int(s) for s in a.seeds.split(",")]))
    return np.array([c for c, _ in counts]), counts[0][1]


def main() -> None:
    ap = condition_parser(__doc__.splitlines()[0])
    ap.add_argument("--strategies", default="uncertain,time-aware")
    ap.add_argument("--estimator", default="kf")
    ap.add_argument("--drag", default="none")
    a = parse_conditions(ap)
    with ProcessPoolExecutor(max_workers=a.jobs) as pool:
        for rate in (float(r) for r in a.rates.split(",")):
            for noise in (float(n) for n in a.noise.split(",")):
                first = None
                for s in a.strategies.split(","):
                    c, f = seed_counts(pool, s, a, rate, noise)
                    line = count_line(f"{rate:g} Hz sigma={noise:g} {s}/{a.estimator}", c, f)
                    if first is None:
                        first = c
                    else:
                        line += f"; paired difference {interval(c - first)}"
                    print(line, flush=True)


if __name__ == "__main__":
    main()
