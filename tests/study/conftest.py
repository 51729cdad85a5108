"""Small seeded studies shared by the study tests (each computed once per session)."""

from __future__ import annotations

import pyarrow.parquet as pq
import pytest

from ballcatch.study import StudyDesign, parse_factors, run_study

#: 4 cells x 315 throws: both strategies at once, 30 Hz, noise 0 and 0.025 m.
SMALL_FACTORS = ["timing=at-once", "rate=30", "noise=0,0.025", "pose=standard",
                 "limits=cyton", "grid=centred"]


def design_of(tokens, seed=7, throws=None) -> StudyDesign:
    return StudyDesign(levels=tuple(parse_factors(tokens).items()), seed=seed, throws=throws)


@pytest.fixture(scope="session")
def make_design():
    """``make_design(tokens, seed=7, throws=None)``: a StudyDesign from FACTOR=V tokens."""
    return design_of


@pytest.fixture(scope="session")
def small_study(tmp_path_factory):
    """The small study with its report: (outputs, trials table, summary table)."""
    out = tmp_path_factory.mktemp("small-study")
    res = run_study(design_of(SMALL_FACTORS), out, workers=1)
    return res, pq.read_table(res.trials), pq.read_table(res.summary)
