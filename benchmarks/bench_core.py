"""Per-frame cost of estimate + strategy + control, and the time of one simulated trial.

    python3 benchmarks/bench_core.py [--frames 2000] [--trials 50]

Prints medians measured in this run (single trial, N = 1), plus the same
per-frame pipeline on a batch of 315 trials for the per-trial cost in a batch.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from ballcatch.control import VelocityController
from ballcatch.estimation import LeastSquares
from ballcatch.perception import PerceptionModel
from ballcatch.robot import CYTON_3DOF, STANDARD_POSE, forward
from ballcatch.sim import SimConfig, simulate_trial
from ballcatch.strategies import ArmState, make_strategy
from ballcatch.throws import landing_grid, position, throw_to


def frame_costs(n_trials: int, frames: int, strategy: str, rate: float = 120.0) -> list[float]:
    ts = landing_grid()
    idx = np.arange(n_trials) % len(ts)
    p0, v = ts.p0[idx], ts.v[idx]
    arm = CYTON_3DOF
    ctrl = VelocityController()
    costs = []
    while len(costs) < frames:
        est = LeastSquares()
        est.reset(n_trials)
        q = np.broadcast_to(STANDARD_POSE, (n_trials, 3)).copy()
        ee = forward(arm, q)
        strat = make_strategy(strategy, "at-once", **({"height": 0.1773} if strategy == "fixed-height" else {}))
        strat.reset(n_trials, arm, rate, ee)
        rng = np.random.default_rng(0)
        for k in range(int(0.9 * rate)):
            t = k / rate
            meas = position(p0, v, np.full(n_trials, t)) + rng.normal(0, 0.01, (n_trials, 3))
            valid = np.ones(n_trials, bool)
            t0 = time.perf_counter()
            est.update(np.full(n_trials, t), meas, valid)
            tgt = strat.target(est.prediction(), ArmState(q=q, ee=ee), t)
            qd = ctrl.command(arm, q, tgt.point, tgt.move, 1 / rate, arm.max_speed)
            costs.append(time.perf_counter() - t0)
            q = np.clip(q + qd / rate, arm.q_min, arm.q_max)
            ee = forward(arm, q)
    return costs[:frames]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=2000)
    ap.add_argument("--trials", type=int, default=50)
    args = ap.parse_args()
    print("per-frame estimate + strategy + control (least squares, 120 Hz, noise 0.01 m)")
    for strategy in ("closest-point", "fixed-height"):
        c1 = frame_costs(1, args.frames, strategy)
        cb = frame_costs(315, max(200, args.frames // 10), strategy)
        print(f"  {strategy:<14} N=1: median {statistics.median(c1) * 1e6:7.1f} us/frame "
              f"({len(c1)} frames); N=315: {statistics.median(cb) * 1e6 / 315:6.2f} us/trial-frame")
    th = throw_to((0.1, 0.3))
    for rate in (30.0, 120.0):
        cfg = SimConfig(perception=PerceptionModel(rate=rate, noise=0.01))
        times = []
        for s in range(args.trials):
            t0 = time.perf_counter()
            simulate_trial(cfg, th.p0[0], th.v[0], q0=STANDARD_POSE, noise=0.01, seed=s, log=False)
            times.append(time.perf_counter() - t0)
        print(f"one simulated trial (closest point, {rate:g} Hz, 1 s flight, physics 1 ms): "
              f"median {statistics.median(times) * 1e3:.2f} ms over {args.trials} trials")


if __name__ == "__main__":
    main()
