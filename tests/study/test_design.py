"""The factorial design: cell ids, seeds, groups, factor parsing and its errors."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from ballcatch.rng import derive_seed
from ballcatch.study.design import (
    DEFAULT_LEVELS,
    FACTORS,
    QUICK_LEVELS,
    StudyDesign,
    cell_id,
    cell_order,
    parse_factors,
    trial_seeds,
    valid_levels,
)
from ballcatch.study.execute import make_tasks


def test_default_design_is_the_full_factorial_of_spec_9():
    d = StudyDesign()
    cells = d.cells()
    assert d.n_cells == len(cells) == 2 * 2 * 5 * 2 * 2 * 2 * 2 == 320
    assert d.n_trials == 100_800
    assert len({c.cell_id for c in cells}) == 320
    combos = {tuple(c.levels()[f] for f in FACTORS) for c in cells}
    assert len(combos) == 320
    # Groups by (strategy, timing, rate): 8 calls of 40 cells x 315 = 12,600 trials.
    tasks = make_tasks(cells, 0, None)
    assert len(tasks) == 8 and {t.n_trials for t in tasks} == {12_600}
    assert all(len({(c.strategy, c.timing, c.rate) for c in t.cells}) == 1 for t in tasks)


def test_cell_id_is_the_hash_of_the_canonical_level_names_and_values():
    levels = {"strategy": "closest-point", "timing": "wait", "rate": 120.0, "noise": 0.025,
              "pose": "standard", "limits": "cyton", "grid": "centred", "estimator": "kf",
              "motion": "velocity", "drag": "none"}
    # The documented formula, written out independently: sha256 of the sorted JSON of the
    # levels as typed, first 8 bytes big-endian, top bit dropped.
    text = ('{"drag":"none","estimator":"kf","grid":"centred","limits":"cyton",'
            '"motion":"velocity","noise":"0.025","pose":"standard","rate":"120",'
            '"strategy":"closest-point","timing":"wait"}')
    want = int(hashlib.sha256(text.encode()).hexdigest()[:16], 16) >> 1
    assert cell_id(levels) == want
    assert cell_id({**levels, "rate": 120}) == want  # values, not their spelling
    assert 0 <= want < 2**63


def test_cell_ids_are_distinct_over_the_whole_valid_factorial():
    valid = valid_levels()
    combos = [{}]
    for f in FACTORS:
        combos = [{**c, f: v} for c in combos for v in valid[f]]
    ids = {cell_id(c) for c in combos}
    assert len(ids) == len(combos) == int(np.prod([len(valid[f]) for f in FACTORS]))


def test_cell_order_is_mixed_radix_over_every_valid_level():
    valid = valid_levels()
    n_total = int(np.prod([len(valid[f]) for f in FACTORS]))
    assert cell_order({f: valid[f][-1] for f in FACTORS}) == n_total - 1
    base = {f: valid[f][0] for f in FACTORS}
    assert cell_order(base) == 0
    assert cell_order({**base, "world": "mujoco"}) == 1  # the last factor counts by one
    assert cell_order({**base, "drag": "tennis"}) == len(valid["world"])
    cells = StudyDesign().cells()
    assert [c.order for c in cells] == sorted(c.order for c in cells)


def test_registering_an_estimator_and_a_strategy_keeps_every_id_and_seed(monkeypatch):
    from ballcatch import estimation, strategies
    from ballcatch.estimation import KalmanFilter
    from ballcatch.strategies import ClosestPoint

    design = StudyDesign()
    before = {c.label(): (c.cell_id, trial_seeds(0, c.cell_id, np.arange(315)))
              for c in design.cells()}
    monkeypatch.setitem(estimation.ESTIMATORS, "aaa-first", lambda: KalmanFilter())
    monkeypatch.setitem(strategies.STRATEGIES, "aaa-strategy", ClosestPoint)
    assert "aaa-first" in valid_levels()["estimator"]
    assert "aaa-strategy" in valid_levels()["strategy"]
    after = StudyDesign().cells()
    assert len(after) == len(before)
    for c in after:
        cid, seeds = before[c.label()]
        assert c.cell_id == cid
        np.testing.assert_array_equal(trial_seeds(0, c.cell_id, np.arange(315)), seeds)


def test_a_restricted_design_keeps_the_full_designs_ids_and_seeds():
    full = {c.levels()["strategy"] + str(c.levels()): c.cell_id for c in StudyDesign().cells()}
    sub = StudyDesign(levels=tuple(parse_factors(
        ["noise=0.025", "rate=120", "strategy=closest-point"]).items()), seed=3)
    assert sub.n_cells == 2 * 8
    for c in sub.cells():
        assert full[c.levels()["strategy"] + str(c.levels())] == c.cell_id
    s = trial_seeds(3, 17, np.arange(4))
    np.testing.assert_array_equal(s, derive_seed(3, 17, np.arange(4)))
    assert s.dtype == np.uint64 and len(set(s.tolist())) == 4


def test_quick_design_is_16_cells():
    d = StudyDesign(levels=tuple(QUICK_LEVELS.items()))
    assert d.n_cells == 16 and d.level("noise") == (0.0, 0.025)
    assert d.level("rate") == (30.0, 120.0) and d.level("pose") == ("standard",)


def test_parse_factors_normalises_numbers_and_order():
    lv = parse_factors(["noise=0.010,0", "rate=120.0,30", "strategy=closest-point"])
    assert lv["noise"] == (0.0, 0.01) and lv["rate"] == (30.0, 120.0)
    assert lv["strategy"] == ("closest-point",) and lv["grid"] == DEFAULT_LEVELS["grid"]


@pytest.mark.parametrize("tokens,match", [
    (["noise=0.02"], r"unknown noise '0.02'; valid: 0, 0.01, 0.025, 0.05, 0.1"),
    (["strategy=magic"], r"unknown strategy 'magic'; valid: fixed-height, closest-point"),
    (["colour=red"], r"unknown factor 'colour'; valid: strategy, timing, rate, noise, pose"),
    (["rate=fast"], r"unknown rate 'fast'; valid: 30, 120"),
    (["pose"], r"FACTOR=V1,V2"),
    (["grid="], r"needs at least one value; valid: centred, shifted"),
    (["rate=30", "rate=120"], r"given twice"),
    (["estimator=lsq"], r"unknown estimator 'lsq'; valid: ls, ls-g, rls, rls-g, rls-f0.98, kf"),
    (["motion=spline"], r"unknown motion 'spline'; valid: velocity, trapezoid, quintic, ruckig"),
    (["drag=golf"], r"unknown drag 'golf'; valid: none, tennis, foam$"),
    (["drag="], r"drag needs at least one value; valid: none, tennis, foam"),
])
def test_bad_factors_name_the_valid_ones(tokens, match):
    with pytest.raises(ValueError, match=match):
        parse_factors(tokens)


def test_new_factors_parse_and_default_to_the_reference_model():
    lv = parse_factors(["estimator=kf,ls", "motion=ruckig", "drag=tennis"])
    assert lv["estimator"] == ("ls", "kf")  # canonical (registry) order
    assert lv["motion"] == ("ruckig",) and lv["drag"] == ("tennis",)
    assert DEFAULT_LEVELS["estimator"] == ("ls",) and DEFAULT_LEVELS["motion"] == ("velocity",)
    assert DEFAULT_LEVELS["drag"] == ("none",)
    d = StudyDesign(levels=tuple(lv.items()))
    # SimConfig-level factors are part of the group key: 2 estimators -> twice the groups.
    assert len(d.groups()) == 2 * 2 * 2 * 2
    assert all(len({c.estimator for c in cs}) == 1 for cs in d.groups().values())
    c = d.cells()[0]
    assert c.group == (c.strategy, c.timing, c.rate, c.estimator, c.motion, c.drag, c.world)


def test_sim_config_passes_estimator_motion_and_drag_through():
    from ballcatch.study.conditions import sim_config, start_delay

    cfg = sim_config("closest-point", "at-once", 120.0, "kf", "trapezoid", "foam")
    assert cfg.estimator == "kf" and cfg.motion == "trapezoid"
    assert cfg.drag is not None and cfg.drag.k > 0
    assert sim_config("closest-point", "at-once", 30.0).drag is None
    # Least squares needs 3 frames: the third is 2 frames after release, on the 1 ms grid.
    assert start_delay("ls", 30.0) == 0.067 and start_delay("ls", 120.0) == 0.017
    assert start_delay("kf", 30.0) == 0.1  # 4 samples


def test_presets():
    from ballcatch.study.design import COMPARE_LEVELS, CONTROL_LEVELS

    cmp_ = StudyDesign(levels=tuple(COMPARE_LEVELS.items()))
    # strategy x timing x estimator x noise x rate x drag
    assert cmp_.n_cells == 4 * 2 * 3 * 3 * 2 * 2
    assert cmp_.level("strategy") == ("fixed-height", "closest-point", "time-aware", "uncertain")
    ctl = StudyDesign(levels=tuple(CONTROL_LEVELS.items()))
    assert ctl.n_cells == 2 * 3 * 2 * 2 and ctl.level("timing") == ("at-once",)
    # Planner groups are split one cell per task so two workers share them.
    tasks = make_tasks(ctl.cells(), 0, None)
    slow = [t for t in tasks if t.motion != "velocity"]
    assert slow and all(len(t.cells) == 1 for t in slow)
    assert all(len(t.cells) == 2 for t in tasks if t.motion == "velocity")
    assert sum(t.n_trials for t in tasks) == ctl.n_trials


def test_design_round_trips_through_json():
    d = StudyDesign(levels=tuple(parse_factors(["noise=0,0.1"]).items()), seed=9,
                    throws=(5, 1, 3))
    again = StudyDesign.from_json(d.to_json())
    assert again == d and again.throws == (1, 3, 5)
    assert [c.cell_id for c in again.cells()] == [c.cell_id for c in d.cells()]
    with pytest.raises(ValueError, match="throw indices"):
        StudyDesign(throws=(400,))


def test_world_factor_defaults_to_kinematic_and_keeps_the_ids():
    lv = parse_factors(["world=mujoco,kinematic"])
    assert lv["world"] == ("kinematic", "mujoco") and DEFAULT_LEVELS["world"] == ("kinematic",)
    d = StudyDesign(levels=tuple(lv.items()))
    kin = [c for c in d.cells() if c.world == "kinematic"]
    phys = [c for c in d.cells() if c.world == "mujoco"]
    assert len(kin) == len(phys) == StudyDesign().n_cells
    # a kinematic cell's id is the one it had before the world factor existed (its levels'
    # hash without "world"); the MuJoCo twin has its own id but draws its trial seeds from
    # the kinematic twin's, so both worlds see the same noise per throw
    levels = {f: getattr(kin[0], f) for f in FACTORS if f != "world"}
    assert kin[0].cell_id == cell_id(levels)
    assert phys[0].cell_id != kin[0].cell_id and phys[0].seed_id == kin[0].seed_id
    from ballcatch.study.execute import cell_batch

    idx = np.arange(5)
    np.testing.assert_array_equal(cell_batch(phys[0], idx, 3).seed, cell_batch(kin[0], idx, 3).seed)
    with pytest.raises(ValueError, match="unknown world"):
        parse_factors(["world=bullet"])
    from ballcatch.study.cost import WORLD_MS
    from ballcatch.study.design import WORLD_LEVELS
    from ballcatch.study.execute import WORLD_HOSTS

    assert set(WORLD_HOSTS) == set(WORLD_MS) == set(WORLD_LEVELS)
