"""The vectorised simulator: one simulate_batch call == a loop of simulate_trial, every field.

Run as separate executions of the same trials (same seeds): a few hundred
trials across strategies, timings, noise levels, poses, limits and both grids.
Also: a study table row is exactly the record of its trial re-run alone.
"""

from __future__ import annotations

import zlib

import numpy as np
import pytest

from ballcatch.sim import (
    RECORD_COLUMNS,
    TrialBatch,
    TrialRecord,
    record,
    simulate_batch,
    simulate_trial,
)
from ballcatch.study.conditions import grid_throws, limit_arm, pose_q, sim_config
from ballcatch.study.design import condition_id, trial_seeds


def _mixed_batch(rng: np.random.Generator, n: int, seed: int):
    """n trials with random throw, grid, pose, limits and noise level."""
    grids = rng.choice(["centred", "shifted"], n)
    throw = rng.integers(0, 315, n)
    p0 = np.stack([grid_throws(g).p0[i] for g, i in zip(grids, throw, strict=True)])
    v = np.stack([grid_throws(g).v[i] for g, i in zip(grids, throw, strict=True)])
    q0 = np.stack([pose_q(p) for p in rng.choice(["standard", "manipulability"], n)])
    ms = np.stack([limit_arm(lim).max_speed for lim in rng.choice(["cyton", "relaxed"], n)])
    noise = rng.choice([0.0, 0.01, 0.025, 0.05, 0.1], n)
    seeds = trial_seeds(seed, 3, np.arange(n))
    return TrialBatch(p0=p0, v=v, q0=q0, max_speed=ms, noise=noise, seed=seeds)


@pytest.mark.parametrize("strategy,timing,rate,n", [
    ("closest-point", "at-once", 30.0, 60), ("closest-point", "wait", 30.0, 40),
    ("fixed-height", "at-once", 30.0, 40), ("fixed-height", "wait", 30.0, 40),
    ("closest-point", "at-once", 120.0, 12), ("uncertain", "at-once", 30.0, 12),
    ("uncertain", "wait", 30.0, 12),
])
def test_batch_records_equal_loop_records_every_field(strategy, timing, rate, n):
    rng = np.random.default_rng(zlib.crc32(f"{strategy}/{timing}/{rate}".encode()))
    batch = _mixed_batch(rng, n, seed=11)
    cfg = sim_config(strategy, timing, rate)
    result = simulate_batch(cfg, batch)
    caught = 0
    for i in range(n):
        alone = simulate_trial(cfg, batch.p0[i], batch.v[i], q0=batch.q0[i],
                               max_speed=batch.max_speed[i], noise=float(batch.noise[i]),
                               seed=int(batch.seed[i]), log=False)
        together = record(result, i, int(batch.seed[i]))
        a, b = alone.summary(), together.summary()
        assert a.keys() == b.keys() and len(a) >= 15
        for key in a:  # exact equality, float by float
            assert a[key] == b[key], (i, key, a[key], b[key])
        caught += alone.caught
    if strategy == "closest-point" and timing == "at-once":
        assert caught > 0  # the comparison covers caught trials too


def test_study_table_row_is_the_record_of_the_trial_rerun_alone(small_study):
    _, trials, _ = small_study
    rows = trials.to_pylist()
    rng = np.random.default_rng(5)
    picks = [rows[i] for i in rng.choice(len(rows), 16, replace=False)]
    picks += [r for r in rows if r["caught"]][:4]
    for row in picks:
        throws = grid_throws(row["grid"])
        i = row["throw_index"]
        assert row["seed"] == int(trial_seeds(7, condition_id(row), np.array([i]))[0])
        rec = simulate_trial(sim_config(row["strategy"], row["timing"], row["rate"]),
                             throws.p0[i], throws.v[i], q0=pose_q(row["pose"]),
                             max_speed=limit_arm(row["limits"]).max_speed, noise=row["noise"],
                             seed=row["seed"], log=False)
        for key in RECORD_COLUMNS:  # a None in the record is a null in the table
            assert row[key] == rec.summary()[key], (key, row[key], rec.summary()[key])
        # ... and the table row reads back as the very same record.
        assert TrialRecord.from_columns({k: [row[k]] for k in RECORD_COLUMNS}, 0) == rec


def test_every_record_field_is_a_table_column(small_study):
    from dataclasses import fields

    from ballcatch.sim import TrialRecord

    _, trials, _ = small_study
    for f in fields(TrialRecord):
        if f.name != "logs":
            assert f.name in trials.column_names, f.name
