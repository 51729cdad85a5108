"""When does the camera's noise cost catches? Oracle runs of one condition (docs/interception.md).

For one condition (rate, noise; drag none, default grid, Cyton limits, standard pose) this
runs a strategy on the delay-feasible throws with the cell's own measurement draws, but
noise-free before (``early clean``) or from (``late clean``) an instant t0, and prints
caught / delay-feasible for each t0. It also prints how many of those throws stay
kinematically feasible when the arm may only leave the standard pose at a later instant
D (perfect information from D on): the time an arm that gains nothing early can afford
to lose.

::

    PYTHONPATH=src python3 benchmarks/interception_oracle.py --rate 120 --noise 0.025 \\
        --t0 0.05,0.1,0.2 --seeds 0

``--known-sigma`` gives the estimator the true noise level (its mean is the same with
q = 0; only the covariance, and so the strategy's probabilities, change). A filter that
estimates its noise from a clean start fit believes it is exact: read ``early clean``
with ``--known-sigma``. Not a test: it prints, it asserts nothing.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np
from interception_crn import cell_inputs, delay_feasible

from ballcatch.perception import measure
from ballcatch.sim import simulate_batch


def caught(strategy: str, estimator: str, rate: float, noise: float, seed: int, t0: float,
           early_clean: bool, known_sigma: bool) -> tuple[int, int]:
    """Caught / delay-feasible with noise-free samples before (or from) ``t0`` s."""
    cfg, batch = cell_inputs(strategy, estimator, rate, noise, "none", seed)
    if known_sigma and noise > 0:
        cfg = replace(cfg, estimator_params=(("sigma", noise),))
    per = cfg.perception

    def hook(k, t, ball):
        clean = (t < t0) if early_clean else (t >= t0)
        level = np.asarray(batch.noise) * (0.0 if clean else 1.0)
        return measure(ball, batch.seed, k, level, per.drop_probability, per.noise_kind)

    res = simulate_batch(cfg, batch, measurements=hook)
    return int(np.sum(res.caught)), len(batch)


def feasible_from(estimator: str, rate: float, delays: list[float]) -> list[int]:
    """Delay-feasible throws still feasible for an arm that leaves the pose at each delay."""
    idx = delay_feasible(estimator, rate, "none")
    return [int(np.intersect1d(idx, delay_feasible(estimator, rate, "none", d)).size)
            for d in delays]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--strategy", default="uncertain")
    ap.add_argument("--estimator", default="kf-q0")
    ap.add_argument("--rate", type=float, default=120.0)
    ap.add_argument("--noise", type=float, default=0.025)
    ap.add_argument("--seeds", default="0")
    ap.add_argument("--t0", default="0.05,0.1,0.2,0.3")
    ap.add_argument("--delays", default="0.025,0.05,0.075,0.1,0.125,0.15,0.2")
    ap.add_argument("--known-sigma", action="store_true")
    a = ap.parse_args()
    seeds = [int(s) for s in a.seeds.split(",")]
    t0s = [float(x) for x in a.t0.split(",")]

    def total(t0, early):
        got = [caught(a.strategy, a.estimator, a.rate, a.noise, s, t0, early, a.known_sigma)
               for s in seeds]
        return sum(g[0] for g in got), sum(g[1] for g in got)

    c, n = total(0.0, True)
    print(f"{a.strategy}/{a.estimator} {a.rate:g} Hz sigma={a.noise:g} seeds {a.seeds}"
          f"{' (sigma known)' if a.known_sigma else ''}: caught {c}/{n} with the noise throughout")
    print("t0 (s) | early clean (noise from t0) | late clean (noise before t0)")
    for t0 in t0s:
        e, l_ = total(t0, True), total(t0, False)
        print(f"{t0:g} | {e[0]}/{e[1]} | {l_[0]}/{l_[1]}")
    delays = [float(x) for x in a.delays.split(",")]
    counts = feasible_from(a.estimator, a.rate, delays)
    print("arm leaves the pose at D (s) | still feasible (per seed)")
    for d, k in zip(delays, counts, strict=True):
        print(f"{d:g} | {k}")


if __name__ == "__main__":
    main()
