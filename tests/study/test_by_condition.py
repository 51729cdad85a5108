"""The study's ``by-condition`` estimator level: which estimator each condition runs, and
that its cells are exactly the cells of the estimator it resolves to."""

from __future__ import annotations

import numpy as np
import pytest

from ballcatch.study.conditions import BY_CONDITION, cell_estimator, start_delay
from ballcatch.study.design import StudyDesign, parse_factors
from ballcatch.study.execute import make_tasks, run_group
from ballcatch.study.tables import design_delays


@pytest.mark.parametrize(("noise", "drag", "expected"), [
    (0.0, "none", "ls"), (0.01, "none", "kf-q0"), (0.025, "none", "kf-q0"),
    (0.0, "tennis", "ekf-drag-adapt+gate"), (0.025, "tennis", "ekf-drag-adapt+gate"),
    (0.01, "foam", "ekf-drag-adapt+gate")])
def test_the_rule(noise, drag, expected):
    assert cell_estimator(BY_CONDITION, noise, drag) == expected
    assert cell_estimator("kf", noise, drag) == "kf"  # any other level is itself


def _design(estimators: str) -> StudyDesign:
    return StudyDesign(levels=tuple(parse_factors(
        ["strategy=uncertain", "timing=at-once", "rate=30", "noise=0,0.01", "pose=standard",
         "limits=cyton", "grid=centred", f"estimator={estimators}"]).items()),
        throws=(20, 150, 160, 170, 290))


def test_by_condition_cells_run_the_resolved_estimator_on_the_same_draws():
    design = _design("by-condition,ls,kf-q0")
    tasks = make_tasks(design.cells(), design.seed, design.throws)
    # a by-condition cell joins the batch of the estimator it resolves to
    assert sorted((t.estimator, len(t.cells)) for t in tasks) == [("kf-q0", 3), ("ls", 3)]
    cols = {}
    for task in tasks:
        for (cid, c), cell in zip(run_group(task), task.cells, strict=True):
            assert cid == cell.cell_id
            cols[(cell.estimator, cell.noise)] = c
    for noise, name in ((0.0, "ls"), (0.01, "kf-q0")):
        a, b = cols[(BY_CONDITION, noise)], cols[(name, noise)]
        assert set(a) == set(b)
        for key in a:
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    assert np.all(cols[(BY_CONDITION, 0.01)]["seed"] == cols[("ls", 0.01)]["seed"])


def test_the_delays_are_those_of_the_resolved_estimators():
    delays = design_delays(_design("by-condition"))
    assert delays == (0.0, start_delay("ls", 30.0), start_delay("kf-q0", 30.0))
    assert start_delay("ls", 30.0) < start_delay("kf-q0", 30.0)  # 3 vs 4 samples
