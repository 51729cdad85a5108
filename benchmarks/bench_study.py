"""Benchmark: the full default study (100,800 trials) on this machine.

Prints the wall time (target <= 60 s on 2 cores), trials/s, and the speed-up
over running ``simulate_trial`` once per trial, measured in the same run on a
sample of trials from every (strategy, timing, rate) group (the loop time of
the whole study is estimated group by group from the sample's mean time per
trial). The sampled re-runs are also checked against the trial table.

    python3 benchmarks/bench_study.py [--out DIR] [--sample N] [--workers W]
"""

from __future__ import annotations

import argparse
import resource
import statistics
import sys
import tempfile
import time

import numpy as np
import pyarrow.parquet as pq

from ballcatch.sim import simulate_trial
from ballcatch.study import StudyDesign, run_study
from ballcatch.study.conditions import grid_throws, limit_arm, pose_q, sim_config
from ballcatch.study.progress import Progress
from ballcatch.study.tables import headline


def _cpu() -> float:
    """User + system CPU seconds of this process and its finished children (the workers)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def loop_sample(trials, per_group: int):
    """Time simulate_trial on ``per_group`` evenly spread trials of each group.

    Returns ({group: (mean s per trial, trials in group)}, mismatches with the table).
    """
    d = trials.select(["strategy", "timing", "rate", "noise", "pose", "limits", "grid",
                       "throw_index", "seed", "caught", "min_distance"]).to_pylist()
    groups: dict[tuple, list[dict]] = {}
    for row in d:
        groups.setdefault((row["strategy"], row["timing"], row["rate"]), []).append(row)
    out, mismatches = {}, 0
    for key, rows in groups.items():
        picks = [rows[i] for i in np.linspace(0, len(rows) - 1, per_group).astype(int)]
        cfg = sim_config(*key)
        times = []
        for r in picks:
            throws = grid_throws(r["grid"])
            i = r["throw_index"]
            t0 = time.perf_counter()
            rec = simulate_trial(cfg, throws.p0[i], throws.v[i], q0=pose_q(r["pose"]),
                                 max_speed=limit_arm(r["limits"]).max_speed, noise=r["noise"],
                                 seed=r["seed"], log=False)
            times.append(time.perf_counter() - t0)
            mismatches += (rec.caught != r["caught"]) or (rec.min_distance != r["min_distance"])
        out[key] = (statistics.fmean(times), len(rows))
    return out, mismatches


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None, help="output folder (default: a temporary one)")
    ap.add_argument("--sample", type=int, default=6, help="simulate_trial runs per group")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    design = StudyDesign()
    with tempfile.TemporaryDirectory(prefix="bench-study-") as tmp:
        out = args.out or tmp
        cpu0 = _cpu()
        t0 = time.perf_counter()
        res = run_study(design, out, workers=args.workers, progress=Progress(sys.stderr))
        wall = time.perf_counter() - t0
        cpu = _cpu() - cpu0
        trials = pq.read_table(res.trials)
        summary = pq.read_table(res.summary)
        sample, mismatches = loop_sample(trials, args.sample)
    n = design.n_trials
    loop_est = sum(mean * count for mean, count in sample.values())
    t = res.timings
    print(f"full default study: {n:,} trials, {design.n_cells} cells, {args.workers} workers")
    print(f"wall time            {wall:8.1f} s   (target <= 60 s)")
    print(f"  simulation         {t['simulate_s']:8.1f} s")
    print(f"  feasibility bound  {t['feasibility_s']:8.1f} s")
    print(f"  tables             {t['assemble_s'] - t['feasibility_s']:8.1f} s")
    print(f"  report             {t['report_s']:8.1f} s")
    print(f"CPU time             {cpu:8.1f} s   (this process + workers; on {args.workers} idle "
          f"cores the wall time is about {cpu / args.workers:.0f} s or more)")
    print(f"throughput           {n / wall:8.0f} trials/s overall, "
          f"{n / t['simulate_s']:.0f} trials/s simulating")
    print(f"simulate_trial loop  {loop_est:8.1f} s estimated for all trials "
          f"({args.sample} per group, {len(sample)} groups):")
    for (s, tm, rate), (mean, count) in sorted(sample.items()):
        print(f"    {s:14s} {tm:8s} {rate:5.0f} Hz  {1e3 * mean:7.1f} ms/trial x {count}")
    print(f"speed-up             {loop_est / wall:8.0f} x over the whole study's wall time "
          f"(target >= 50 x); {loop_est / t['simulate_s']:.0f} x over the simulation phase")
    print(f"sampled re-runs that differ from the table: {mismatches}")
    for lim in ("cyton", "relaxed"):
        h = headline(summary, limits=lim)
        cols = "  ".join(f"{r:.0f}Hz/{nz:g}" for r, nz in h["columns"])
        print(f"headline ({lim} limits, standard pose, centred grid): caught/feasible/total")
        print(f"    {'':24s}{cols}")
        for row in h["rows"]:
            cells = "  ".join("-" if c is None else f"{c[0]}/{c[1]}/{c[2]}" for c in row["cells"])
            print(f"    {row['strategy'] + '/' + row['timing']:24s}{cells}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
