"""Where a strategy's misses are, by the throw's starting slack (docs/interception.md).

For one condition (rate, noise; drag none, default grid, Cyton limits, standard pose) this
runs a strategy on the delay-feasible throws, once with the cell's noise and once
noise-free, and prints:

* caught by *starting slack*: the largest time margin (s) over the true path for an arm
  that leaves the standard pose at the first prediction (4 samples) — how much time a
  throw leaves for early mistakes;
* each miss classed as *information* (at the closest approach the hand is within 5 mm of
  the last prediction, perpendicular to the path: it went where the data said) or *late*
  (still travelling), and for the late ones when the true ball stopped being reachable from
  the arm's actual state (the best true-path margin from the arm at 0.1 s);
* with ``--at``, by phase: how many throws are still catchable (a true-path margin >= 0)
  from the arm's actual state at each instant D, beside the noise-free run's arm and an
  arm held at the standard pose until D — where along the flight the misses are decided.

::

    PYTHONPATH=src python3 benchmarks/interception_slack.py --rate 120 --noise 0.025 \
        --at 0.05,0.1,0.15,0.2,0.5,0.75

Not a test: it prints, it asserts nothing.
"""

from __future__ import annotations

import argparse

import numpy as np
from interception_crn import cell_inputs

from ballcatch.sim import simulate_batch
from ballcatch.strategies.interception import reach_times
from ballcatch.study.conditions import STUDY_ARM, limit_arm
from ballcatch.throws.projectile import G

BINS = ((-1.0, 0.0), (0.0, 0.05), (0.05, 0.1), (0.1, 0.2), (0.2, 0.4), (0.4, 9.0))
ON_PREDICTION = 0.005  # m: hand within this of the last prediction = an information miss


def run(strategy, estimator, rate, noise, seed):
    cfg, batch = cell_inputs(strategy, estimator, rate, noise, "none", seed)
    return simulate_batch(cfg, batch, log=True), batch


def best_margin(p0, v, t0, q, ms):
    """Largest time margin (s) over the true drag-free path (1 ms steps after ``t0`` s) for
    an arm at joints ``q`` at ``t0`` (-inf: no reachable point)."""
    arm = STUDY_ARM
    tt = np.arange(t0, t0 + 2.0, 1e-3)
    ball = p0 + tt[:, None] * v - 0.5 * G * tt[:, None] ** 2 * np.array([0.0, 0.0, 1.0])
    rel = ball - np.array([0.0, 0.0, arm.L1])
    inside = (np.linalg.norm(rel, axis=1) <= arm.reach) & (ball[:, 2] >= 0)
    if not inside.any():
        return -np.inf
    tr, _ = reach_times(arm, ball[inside][None], q[None], ms[None])
    return float(np.max(tt[inside] - t0 - tr[0]))


def perpendicular_miss(logs, i, k):
    """(prediction - ball, hand - prediction) perpendicular to the predicted velocity (m)."""
    c, tau = logs["coef"][k, i], logs["t"][k, i] - logs["t_ref"][k, i]
    pred = c[:, 0] + tau * (c[:, 1] + tau * c[:, 2])
    v = c[:, 1] + 2 * tau * c[:, 2]
    u = v / np.linalg.norm(v)

    def perp(x):
        return float(np.linalg.norm(x - np.dot(x, u) * u))

    return perp(pred - logs["ball"][k, i]), perp(logs["ee"][k, i] - pred)


def catchable(b, logs, t, at, ms):
    """Throws with a true-path margin >= 0 from the logged arm ``logs["q"]`` at ``at`` s, or
    from the standard pose held until then (``logs`` None)."""
    k = int(np.argmin(np.abs(t - at)))
    q = b.q0 if logs is None else logs["q"][k]
    return sum(best_margin(b.p0[i], b.v[i], t[k], q[i], ms) >= 0 for i in range(len(b.p0)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--strategy", default="uncertain")
    ap.add_argument("--estimator", default="kf-q0")
    ap.add_argument("--rate", type=float, default=120.0)
    ap.add_argument("--noise", type=float, default=0.025)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--at", default="", help="instants (s) for the still-catchable counts")
    a = ap.parse_args()
    res, b = run(a.strategy, a.estimator, a.rate, a.noise, a.seed)
    ref, _ = run(a.strategy, a.estimator, a.rate, 0.0, a.seed)
    L = res.logs
    t = L["t"][:, 0]
    ms = limit_arm("cyton").max_speed
    k0 = int(np.argmax(L["pred_ok"].any(axis=1)))
    n = res.caught.size
    slack = np.array([best_margin(b.p0[i], b.v[i], t[k0], L["q"][0, i], ms) for i in range(n)])
    print(f"{a.strategy}/{a.estimator} {a.rate:g} Hz sigma={a.noise:g} seed {a.seed}: "
          f"caught {int(res.caught.sum())}/{n} (noise-free {int(ref.caught.sum())})")
    print("starting slack (s) | caught | noise-free")
    for lo, hi in BINS:
        s = (slack >= lo) & (slack < hi)
        print(f"[{lo:g}, {hi:g}) | {int(res.caught[s].sum())}/{int(s.sum())} | "
              f"{int(ref.caught[s].sum())}")
    info = late = gone = 0
    for i in np.flatnonzero(~res.caught):
        k = int(np.argmin(np.abs(t - res.min_distance_time[i])))
        _, track = perpendicular_miss(L, i, k)
        if track <= ON_PREDICTION:
            info += 1
            continue
        late += 1
        k1 = int(np.argmin(np.abs(t - 0.1)))
        gone += best_margin(b.p0[i], b.v[i], t[k1], L["q"][k1, i], ms) < 0
    print(f"misses: {info} information (hand on the last prediction), {late} late; "
          f"of the late, {gone} no longer reachable from the arm's state at 0.1 s")
    if a.at:
        print("still catchable at D (s) | this run | noise-free run | held at the pose")
        for d in (float(x) for x in a.at.split(",")):
            print(f"{d:g} | {catchable(b, L, t, d, ms)} | {catchable(b, ref.logs, t, d, ms)} | "
                  f"{catchable(b, None, t, d, ms)}")


if __name__ == "__main__":
    main()
