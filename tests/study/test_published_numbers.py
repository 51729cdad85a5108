"""docs/study.md publishes what the code computes: a few of its headline cells are re-run
(full 315 throws each, seed 0, about 2 s) and compared with the generated block; the block
is exactly what scripts/study_doc_numbers.py prints for its numbers. When this fails, run
``PYTHONPATH=src python3 scripts/study_doc_numbers.py --write``."""

from __future__ import annotations

from pathlib import Path

import pyarrow.parquet as pq
import pytest

from ballcatch.study import run_study
from ballcatch.study.published import (
    headline_cells,
    headline_design,
    headline_markdown,
    parse_headline,
    read_block,
)

DOC = Path(__file__).resolve().parents[2] / "docs" / "study.md"


def test_block_is_the_scripts_rendering_of_its_numbers():
    block = read_block(DOC)
    cells = parse_headline(block)
    assert len(cells) == 2 * 4 * 6  # limits x series x (rate, noise): nothing missing
    assert headline_markdown(cells) == block


def test_published_cells_match_a_rerun(tmp_path):
    # the noisy cells are the ones that drift when estimation or control changes
    design = headline_design(strategy="closest-point", timing="at-once", rate="30",
                             noise="0.01,0.025", limits="cyton,relaxed")
    res = run_study(design, tmp_path, workers=1, report=False, progress=False)
    got = headline_cells(pq.read_table(res.summary).to_pylist())
    assert len(got) == 4
    published = parse_headline(read_block(DOC))
    for key, value in got.items():
        assert published[key] == value, (key, published[key], value)


@pytest.mark.parametrize(("strategy", "estimator"), [("time-aware", "kf"),
                                                    ("uncertain", "by-condition")])
def test_compare_headline_cells_match_a_rerun(tmp_path, strategy, estimator):
    from ballcatch.study.published import preset_design, table_rows

    design = preset_design("compare")
    levels = dict(design.levels)
    levels.update(strategy=(strategy,), timing=("at-once",), rate=(30.0,), noise=(0.01,),
                  estimator=(estimator,))
    from ballcatch.study import StudyDesign

    res = run_study(StudyDesign(levels=tuple(levels.items()), seed=0), tmp_path, workers=1,
                    report=False, progress=False)
    rows = {r["drag"]: r for r in pq.read_table(res.summary).to_pylist()}
    published = {}
    drag = None
    for cells in table_rows(read_block(DOC, "compare-headline")):
        if cells[0].startswith("drag "):
            drag = cells[0].split()[1]
        elif cells[0] == f"{strategy}/{estimator}":
            published[drag] = cells[2]  # the 30 Hz, 0.01 m column
    for d in ("none", "tennis"):
        r = rows[d]
        assert published[d] == f"{r['caught']}/{r['feasible']}/{r['feasible_delayed']}", d


def test_ranking_block_is_consistent():
    from ballcatch.study.published import table_rows

    rows = table_rows(read_block(DOC, "compare-ranking"))[2:]
    assert len(rows) == 24  # 4 strategies x 2 timings x 3 estimators
    caught = [int(r[2]) for r in rows]
    assert caught == sorted(caught, reverse=True)
    for r in rows:
        assert r[7] == f"{100 * int(r[2]) / int(r[3]):.1f}%"
        assert int(r[6]) == 12 * 315
        # The information bound: at most the delay-feasible throws, at least the catches
        # (an expected count; every cell of the published run holds it).
        assert int(r[2]) <= float(r[5]) <= int(r[4])


def test_control_block_is_consistent():
    from ballcatch.study.published import table_rows

    rows = table_rows(read_block(DOC, "control-motion"))[2:]
    assert [r[0] for r in rows] == [f"{s}/{m}" for s in ("closest-point", "time-aware")
                                    for m in ("velocity", "trapezoid", "ruckig")]
    for r in rows:
        assert int(r[1]) <= int(r[2]) <= int(r[3]) == 4 * 315
        med, mx, jmed, jmx = (float(x) for x in r[4:8])
        assert med <= mx and jmed <= jmx
