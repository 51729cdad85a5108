"""``--engine ray`` against a real local Ray instance: identical results to the local engine."""

from __future__ import annotations

import logging
import sys

import pyarrow.parquet as pq
import pytest

from ballcatch.cli.main import main
from ballcatch.study import run_study
from ballcatch.study.engines import make_engine

FACTORS = ["timing=at-once", "rate=30,120", "noise=0.01", "pose=standard", "limits=cyton",
           "grid=centred"]
THROWS = tuple(range(0, 315, 7))


@pytest.fixture(scope="module")
def ray_local():
    import ray
    ray.init(num_cpus=2, include_dashboard=False, logging_level=logging.ERROR,
             log_to_driver=False)
    yield ray
    ray.shutdown()


def test_ray_engine_gives_the_local_engines_results(ray_local, tmp_path, make_design):
    design = make_design(FACTORS, seed=13, throws=THROWS)
    local = run_study(design, tmp_path / "local", engine="local", workers=1, report=False)
    remote = run_study(design, tmp_path / "ray", engine="ray", report=False)
    assert remote.cells_run == design.n_cells == 4
    a, b = pq.read_table(local.trials), pq.read_table(remote.trials)
    assert a.num_rows == 4 * len(THROWS) and a.equals(b)
    assert pq.read_table(local.summary).equals(pq.read_table(remote.summary))
    assert ray_local.is_initialized()  # a Ray it did not start is left running


def test_missing_ray_is_a_one_line_error(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, "ray", None)  # "import ray" now raises ImportError
    with pytest.raises(ValueError, match=r"needs Ray, which is not installed: pip install"):
        make_engine("ray")
    assert main(["study", "--engine", "ray", "--quick", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "pip install 'ballcatch[ray]'" in err
