"""Is the early decision improvable? One-step rollout of ``uncertain`` (docs/interception.md).

Policy improvement by rollout (Bertsekas): at a decision instant t_d the arm may, instead
of following the strategy, drive every joint at full speed in one of the 8 directions
(±1, ±1, ±1) for ``--horizon`` s and then follow the strategy again. For each real trial
the value of each choice (and of the strategy's own) is its catch fraction over
``--futures`` *posterior-predictive* virtual trials: the true throw drawn from the
posterior given the trial's real measurements up to t_d (drag-free least squares with g
known, the cell's sigma, antithetic Gaussian draws), measured as the real trial up to t_d
(the same samples, so the strategy's arm is the same there) and with fresh noise after.
The trial then runs with the best choice (the strategy's own on ties). If the strategy's
early decision were far from the best bang-bang one given its own continuation, the
rollout would catch more.

Only the *tight* throws (starting slack < 0.2 s on the true path, the bins where the
misses are, ``interception_slack.py``) get rollouts: a selection by the truth, which can
only help the rollout. Cost: the virtual trials (tight x 9 x futures) with the
continuation's posterior goal off (``--rollout-posterior-samples 0``, the default; about
3 min per seed at 32 futures) or the strategy's own (16 draws, several times slower)::

    PYTHONPATH=src python3 benchmarks/interception_rollout.py --seed 0 --at 0.05 \\
        --horizon 0.1 --futures 32

Not a test: it prints, it asserts nothing.
"""

from __future__ import annotations

import argparse
import itertools
import time
from dataclasses import replace

import numpy as np
from interception_crn import cell_inputs
from interception_slack import best_margin

from ballcatch.perception.measurement import measure
from ballcatch.sim import simulate_batch
from ballcatch.sim.config import TrialBatch
from ballcatch.strategies import STRATEGIES, Status, UncertainInterception
from ballcatch.study.conditions import limit_arm
from ballcatch.throws.projectile import G, position

#: The first-stage choices: full speed on every joint, each way (joint offsets in units of
#: the speed limit times the horizon).
DIRECTIONS = np.array(list(itertools.product((-1.0, 1.0), repeat=3)))  # (8, 3)
TIGHT = 0.2  # s: starting slack under which a throw gets rollouts


class ForcedStart(UncertainInterception):
    """``uncertain``, except that from ``plan["t0"]`` to ``plan["t1"]`` (s) the trials with
    ``plan["use"]`` ``(N,)`` drive their joints towards q(t0) + ``plan["offset"]``
    ``(N, 3)`` rad. The plan is a shared dict, set before each run (None: no forcing)."""

    plan: dict | None = None

    def target(self, prediction, state, t):
        tg = super().target(prediction, state, t)
        plan = ForcedStart.plan
        if plan is None:
            return tg
        if abs(t - plan["t0"]) < 1e-9:
            self._q_t0 = state.q.copy()
        if plan["t0"] - 1e-9 <= t < plan["t1"] - 1e-9:
            use = plan["use"]
            goal = tg.q_goal if tg.q_goal is not None else state.q
            tg = replace(tg, q_goal=np.where(use[:, None], self._q_t0 + plan["offset"], goal),
                         status=np.where(use, Status.MOVE, tg.status).astype(np.int8))
        return tg


def posterior_draws(batch: TrialBatch, tk: np.ndarray, futures: int,
                    rng: np.random.Generator) -> np.ndarray:
    """``(N, futures, 2, 3)``: release position (m) and velocity (m/s) drawn from the flat-prior
    posterior given the frames at ``tk`` ``(K,)`` s (x, y and z + g t²/2 lines, the cell's
    sigma), antithetic."""
    a = np.stack([np.ones_like(tk), tk], axis=1)
    inv = np.linalg.inv(a.T @ a)
    meas = np.stack([measure(position(batch.p0, batch.v, t), batch.seed, k, batch.noise)[0]
                     for k, t in enumerate(tk)])  # (K, N, 3)
    meas[..., 2] += 0.5 * G * tk[:, None] ** 2
    coef = np.einsum("ij,jk,kna->nia", inv, a.T, meas)  # (N, 2, 3)
    z = rng.standard_normal((len(batch), futures // 2, 2, 3))
    z = np.concatenate([z, -z], axis=1)
    chol = np.linalg.cholesky(inv)
    return coef[:, None] + np.einsum("ij,nmja->nmia", chol, z) * batch.noise[:, None, None, None]


def past_then_future(batch: TrialBatch, idx: np.ndarray, k_d: int, seed: np.ndarray):
    """The simulator's measurement hook: trial ``idx``'s real samples up to frame ``k_d``,
    then the virtual truth with fresh noise (seeds ``seed``)."""
    p0, v, s, sig = batch.p0[idx], batch.v[idx], batch.seed[idx], batch.noise[idx]

    def hook(k, t, truth):
        if k <= k_d:
            return measure(position(p0, v, t), s, k, sig)
        return measure(truth, seed, k, sig)
    return hook


def rollout_values(cfg, batch: TrialBatch, pick: np.ndarray, draws: np.ndarray, k_d: int,
                   t_d: float, horizon: float, offsets: np.ndarray) -> np.ndarray:
    """``(P, 1 + A)`` catch fractions of the strategy's own choice and of each offset
    ``(A, N, 3)`` for the trials ``pick``, over the draws' virtual trials."""
    n_a, m = 1 + len(offsets), draws.shape[1]
    ii = np.repeat(pick, n_a * m)
    aa = np.tile(np.repeat(np.arange(n_a), m), len(pick))
    mm = np.tile(np.arange(m), len(pick) * n_a)
    seed = (batch.seed[ii] ^ np.uint64(0x9E3779B97F4A7C15)) + mm.astype(np.uint64)
    vb = TrialBatch(p0=draws[ii, mm, 0], v=draws[ii, mm, 1], q0=batch.q0[ii],
                    max_speed=batch.max_speed[ii], noise=batch.noise[ii], seed=seed)
    offset = np.concatenate([np.zeros_like(offsets[:1]), offsets])[aa, ii]  # own choice: 0
    ForcedStart.plan = dict(offset=offset, use=aa > 0, t0=t_d, t1=t_d + horizon)
    res = simulate_batch(cfg, vb, measurements=past_then_future(batch, ii, k_d, seed))
    ForcedStart.plan = None
    return res.caught.reshape(len(pick), n_a, m).mean(axis=2)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0, help="study seed")
    ap.add_argument("--rate", type=float, default=120.0)
    ap.add_argument("--noise", type=float, default=0.025)
    ap.add_argument("--at", type=float, default=0.05, help="decision instant t_d (s)")
    ap.add_argument("--horizon", type=float, default=0.1, help="forced first stage (s)")
    ap.add_argument("--futures", type=int, default=32, help="virtual trials per choice (even)")
    ap.add_argument("--rollout-posterior-samples", type=int, default=0,
                    help="the continuation's posterior draws (the strategy's own: 16)")
    a = ap.parse_args()
    if a.futures < 2 or a.futures % 2:
        ap.error("--futures must be even and >= 2")
    if not (a.at > 0 and a.horizon > 0 and a.noise > 0):
        ap.error("--at, --horizon and --noise must be > 0")
    STRATEGIES["uncertain-forced"] = ForcedStart
    cfg, batch = cell_inputs("uncertain", "kf-q0", a.rate, a.noise, "none", a.seed)
    cfg = replace(cfg, strategy="uncertain-forced")
    start = time.perf_counter()
    base = simulate_batch(cfg, batch)
    k_d = int(round(a.at * a.rate))
    tk = cfg.clock.frame_steps(k_d + 1) * cfg.clock.step  # (k_d + 1,) s: frame instants
    t_d = float(tk[-1])
    ms = limit_arm("cyton").max_speed
    slack = np.array([best_margin(batch.p0[i], batch.v[i], cfg.clock.frame_time(3),
                                  batch.q0[i], ms)
                      for i in range(len(batch))])
    pick = np.flatnonzero(slack < TIGHT)
    draws = posterior_draws(batch, tk, a.futures, np.random.default_rng(1000 + a.seed))
    span = batch.max_speed * (a.horizon + 2 / a.rate)  # (N, 3) rad: beyond the horizon's reach
    offsets = DIRECTIONS[:, None] * span[None]  # (8, N, 3)
    roll_cfg = replace(cfg, strategy_params={"posterior_samples": a.rollout_posterior_samples})
    val = rollout_values(roll_cfg, batch, pick, draws, k_d, t_d, a.horizon, offsets)
    rows = np.arange(len(pick))
    best = np.argmax(val, axis=1)
    best = np.where(val[rows, best] > val[:, 0] + 1e-9, best, 0)
    use = np.zeros(len(batch), bool)
    use[pick[best > 0]] = True
    offset = np.zeros((len(batch), 3))
    offset[pick[best > 0]] = offsets[best[best > 0] - 1, pick[best > 0]]
    ForcedStart.plan = dict(offset=offset, use=use, t0=t_d, t1=t_d + a.horizon)
    res = simulate_batch(cfg, batch)
    ForcedStart.plan = None
    print(f"seed {a.seed}, {a.rate:g} Hz, sigma {a.noise:g} m, t_d {t_d:.3f} s, horizon "
          f"{a.horizon:g} s, {a.futures} futures, {len(pick)} tight throws")
    print(f"rollout values (sum over the tight throws): strategy's own {val[:, 0].sum():.1f}, "
          f"best choice {val[rows, best].sum():.1f}; changed {int(np.sum(best > 0))}")
    print(f"caught: strategy {int(base.caught.sum())}/{len(batch)} (tight "
          f"{int(base.caught[pick].sum())}), rollout {int(res.caught.sum())} (tight "
          f"{int(res.caught[pick].sum())}); {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
