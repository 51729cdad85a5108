"""The feasibility bound is an upper bound on catching: over a sizable seeded study (every
registered strategy, several noise levels, both rates, poses, limit sets and grids) no
trial is caught on a throw marked infeasible, nor before the earliest feasible time."""

from __future__ import annotations

import numpy as np
import pyarrow.parquet as pq
import pytest

from ballcatch.strategies import STRATEGIES
from ballcatch.study import run_study
from ballcatch.study.tables import feasibility_table

STRIDE = tuple(range(0, 315, 5))  # 63 throws spread over the whole grid


@pytest.fixture(scope="module")
def bound_study(tmp_path_factory, make_design):
    design_of = make_design
    fast = [s for s in STRATEGIES if s != "time-aware"]
    big = design_of([f"strategy={','.join(fast)}", "noise=0,0.05", "grid=centred"],
                    seed=21, throws=STRIDE)
    tables = []
    res = run_study(big, tmp_path_factory.mktemp("bound-a"), workers=2, report=False)
    tables.append(pq.read_table(res.trials))
    if "time-aware" in STRATEGIES:  # 10x slower per trial: a smaller slice
        slow = design_of(["strategy=time-aware", "timing=at-once", "rate=30", "noise=0,0.025",
                          "grid=shifted"], seed=21, throws=STRIDE)
        res = run_study(slow, tmp_path_factory.mktemp("bound-b"), workers=2, report=False)
        tables.append(pq.read_table(res.trials))
    return big, [t.to_pydict() for t in tables]


def _cols(tables, name):
    return np.concatenate([np.array([np.nan if x is None else x for x in t[name]])
                           for t in tables])


def test_no_catch_on_an_infeasible_throw_or_before_the_earliest_time(bound_study):
    _, tables = bound_study
    caught = _cols(tables, "caught").astype(bool)
    caught_f = _cols(tables, "caught_frame").astype(bool)
    feas = _cols(tables, "feasible").astype(bool)
    t_feas = _cols(tables, "feasible_time")
    assert caught.size >= 8_000
    assert not np.any(caught & ~feas)
    assert not np.any(caught_f & ~feas)  # the source's frame-instant rule too
    ok = caught
    assert np.all(_cols(tables, "catch_time")[ok] >= t_feas[ok] - 1e-9)
    okf = caught_f
    assert np.all(_cols(tables, "catch_time_frame")[okf] >= t_feas[okf] - 1e-9)
    # Not vacuous: plenty caught, plenty infeasible, and feasible throws missed.
    assert caught.sum() > 400 and (~feas).sum() > 400 and (feas & ~caught).sum() > 400


def test_relaxed_limits_catch_throws_the_cyton_limits_cannot(bound_study):
    _, tables = bound_study
    t = tables[0]
    key = list(zip(t["grid"], t["pose"], t["throw_index"], strict=True))
    cyton_infeasible = {k for k, lim, f in zip(key, t["limits"], t["feasible"], strict=True)
                        if lim == "cyton" and not f}
    relaxed_catches = {k for k, lim, c in zip(key, t["limits"], t["caught"], strict=True)
                       if lim == "relaxed" and c}
    assert len(relaxed_catches & cyton_infeasible) > 10


def test_feasibility_table_covers_every_grid_pose_limit_and_throw(bound_study):
    design, _ = bound_study
    feas = feasibility_table(design).to_pydict()
    n = len(design.level("grid")) * len(design.level("pose")) * len(design.level("limits"))
    assert len(feas["throw_index"]) == n * len(STRIDE)
    # Earliest times are physics steps (multiples of 1 ms) before the ball lands.
    t = np.array([x for x in feas["feasible_time"] if x is not None])
    np.testing.assert_allclose(t * 1000, np.round(t * 1000), atol=1e-9)
    end = np.array(feas["ball_end_time"])[np.array(feas["feasible"])]
    assert np.all(t <= end)
