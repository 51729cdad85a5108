"""Common random numbers: a trial's noise seed derives from its cell's condition only
(rate, noise, grid, drag), so every series compared in one condition sees the same draws."""

from __future__ import annotations

import hashlib
import json

import numpy as np

from ballcatch.rng import derive_seed
from ballcatch.sim import simulate_batch
from ballcatch.study.conditions import sim_config
from ballcatch.study.design import (
    CONDITION_FACTORS,
    Cell,
    StudyDesign,
    cell_id,
    condition_id,
    parse_factors,
)
from ballcatch.study.execute import cell_batch

BASE = dict(strategy="time-aware", timing="at-once", rate=120.0, noise=0.01, pose="standard",
            limits="cyton", grid="centred", estimator="kf", motion="velocity", drag="none",
            world="kinematic")


def _cell(**over) -> Cell:
    lv = {**BASE, **over}
    return Cell(cell_id(lv), **lv)


def test_condition_id_is_the_sha256_of_the_condition_levels_as_typed():
    text = '{"condition":{"drag":"none","grid":"centred","noise":"0.01","rate":"120"}}'
    ref = int.from_bytes(hashlib.sha256(text.encode()).digest()[:8], "big") >> 1
    assert condition_id(BASE) == ref == _cell().seed_id
    assert json.loads(text)["condition"].keys() == set(CONDITION_FACTORS)
    idx = np.arange(6)
    np.testing.assert_array_equal(cell_batch(_cell(), idx, 5).seed, derive_seed(5, ref, idx))


def test_only_the_condition_changes_the_seeds():
    idx = np.arange(315)
    ref = cell_batch(_cell(), idx, 0).seed
    same = dict(strategy="uncertain", timing="wait", estimator="ls-g", motion="ruckig",
                pose="manipulability", limits="relaxed", world="mujoco")
    for factor, level in same.items():
        c = _cell(**{factor: level})
        assert c.cell_id != _cell().cell_id  # the identity still tells cells apart
        np.testing.assert_array_equal(cell_batch(c, idx, 0).seed, ref)
    for factor, level in dict(rate=30.0, noise=0.025, grid="shifted", drag="tennis").items():
        other = cell_batch(_cell(**{factor: level}), idx, 0).seed
        assert not np.any(other == ref), factor
    assert not np.any(cell_batch(_cell(), idx, 1).seed == ref)  # the study seed too


def test_two_strategies_in_one_condition_receive_identical_measurements():
    idx = np.array([3, 77, 150, 222, 301])
    logs = []
    for strategy, estimator in (("time-aware", "kf"), ("uncertain", "ls-g")):
        cell = _cell(strategy=strategy, estimator=estimator)
        res = simulate_batch(sim_config(strategy, "at-once", 120.0, estimator),
                             cell_batch(cell, idx, 2), log=True)
        logs.append(res.logs)
    n = min(len(lg["measured"]) for lg in logs)
    a, b = (np.asarray(lg["measured"][:n]) for lg in logs)
    ball = np.asarray(logs[0]["ball"][:n])
    np.testing.assert_array_equal(np.asarray(logs[0]["ball"][:n]), np.asarray(logs[1]["ball"][:n]))
    np.testing.assert_array_equal(a, b)
    err = a - ball
    assert 0.005 < float(np.std(err)) < 0.02  # real 1 cm draws, not noise-free copies


def test_every_cell_of_a_design_shares_its_conditions_seeds():
    d = StudyDesign(levels=tuple(parse_factors(
        ["strategy=time-aware,uncertain", "estimator=kf,ls", "noise=0.01,0.025",
         "rate=120", "pose=standard", "limits=cyton,relaxed", "grid=centred"]).items()))
    by_noise: dict[float, set[int]] = {}
    for c in d.cells():
        by_noise.setdefault(c.noise, set()).add(c.seed_id)
    assert len(d.cells()) == 2 * 2 * 2 * 2 * 2
    assert all(len(s) == 1 for s in by_noise.values()) and len(by_noise) == 2


def test_resume_recomputes_cells_saved_with_the_older_per_cell_seeds(tmp_path):
    from ballcatch.study import run_study, store

    d = StudyDesign(levels=tuple(parse_factors(
        ["strategy=closest-point", "timing=at-once", "noise=0.01", "rate=30", "pose=standard",
         "limits=cyton", "grid=centred"]).items()), throws=(3, 150))
    first = run_study(d, tmp_path, workers=1, report=False, progress=False)
    assert first.cells_run == 1
    (cell,) = d.cells()
    ident, _ = store.cell_identity(tmp_path, cell.cell_id)
    assert ident["seed_from"] == {"condition": {"rate": "30", "noise": "0.01",
                                                "grid": "centred", "drag": "none"}}
    again = run_study(d, tmp_path, workers=1, report=False, progress=False, resume=True)
    assert (again.cells_run, again.cells_reused) == (0, 1)
    # a cell file written before the condition seeding (no seed_from) is not reused
    old = {k: v for k, v in ident.items() if k != "seed_from"}
    store.write_cell(tmp_path, cell.cell_id, store.read_cell(tmp_path, cell.cell_id), old)
    last = run_study(d, tmp_path, workers=1, report=False, progress=False, resume=True)
    assert (last.cells_run, last.cells_reused) == (1, 0)
