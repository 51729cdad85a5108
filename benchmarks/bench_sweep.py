"""Speed of the prospective gain sweep (SPEC §9): local vectorised engine against Ray.

    python3 benchmarks/bench_sweep.py [--repeats 3] [--no-ray] [--num-cpus N]

Prints the median wall time of the whole sweep (5184 combinations on the first
ball, the successful ones on the second) and combinations/s (5184 / time) for
the local engine and for the Ray engine on a local instance (started once,
startup reported separately), side by side. Checks that both give the same counts.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

from ballcatch.prospective.sweep import run_sweep


def timed(fn, repeats: int) -> tuple[float, object]:
    times, result = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--no-ray", action="store_true")
    ap.add_argument("--num-cpus", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args()

    t_local, local = timed(lambda: run_sweep("local"), args.repeats)
    n = local.counts["combinations"]
    rows = [("local", 1, t_local, local.counts)]
    startup = None
    if not args.no_ray:
        import ray

        t0 = time.perf_counter()
        ray.init(num_cpus=args.num_cpus, include_dashboard=False, logging_level="ERROR",
                 log_to_driver=False)
        startup = time.perf_counter() - t0
        try:
            run_sweep("ray")  # warm the workers
            for shards in sorted({args.num_cpus, 2 * args.num_cpus}):
                t_ray, remote = timed(lambda s=shards: run_sweep("ray", shards=s), args.repeats)
                assert remote.counts == local.counts, (remote.counts, local.counts)
                rows.append((f"ray ({args.num_cpus} CPUs)", shards, t_ray, remote.counts))
        finally:
            ray.shutdown()
    print(f"prospective gain sweep: {n} combinations, median of {args.repeats} runs, "
          f"{os.cpu_count()} cores")
    print(f"{'engine':<16} {'shards':>6} {'time (s)':>9} {'comb/s':>9}  counts (first, second)")
    for name, shards, t, counts in rows:
        print(f"{name:<16} {shards:>6} {t:9.3f} {n / t:9.0f}  "
              f"{counts['caught_first']}, {counts['caught_second']}")
    if startup is not None:
        print(f"ray.init (local instance) took {startup:.2f} s, not included above")


if __name__ == "__main__":
    main()
