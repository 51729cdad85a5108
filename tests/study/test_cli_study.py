"""``ballcatch study``: bad input -> one-line errors (exit 2), unusable output folders fail
before any computation, a tiny run prints where its report is, Ctrl-C keeps finished cells."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from ballcatch.cli.main import main
from ballcatch.study import store

TINY = ["--factors", "strategy=closest-point", "timing=at-once", "rate=30", "noise=0",
        "pose=standard", "limits=cyton", "grid=centred", "--throw-stride", "9"]


def _err(capsys, argv) -> str:
    assert main(["study", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0, err  # one line
    return err


@pytest.mark.parametrize("argv,expected", [
    (["--factors", "noise=0.02"], "unknown noise '0.02'; valid: 0, 0.01, 0.025, 0.05, 0.1"),
    (["--factors", "strategy=best"], "unknown strategy 'best'; valid: fixed-height, closest-point"),
    (["--factors", "speed=1"], "unknown factor 'speed'; valid: strategy, timing, rate, noise"),
    (["--factors", "timing=later"], "unknown timing 'later'; valid: wait, at-once"),
    (["--engine", "spark"], "unknown engine 'spark'; valid: local, ray"),
    (["--address", "auto"], "--address is only for --engine ray"),
])
def test_bad_input_is_a_one_line_error_listing_the_valid_values(capsys, tmp_path, argv, expected):
    err = _err(capsys, [*argv, "--out", str(tmp_path / "o")])
    assert expected in err and err.startswith("ballcatch study: error:")
    assert not (tmp_path / "o").exists()  # nothing was started


def _mount_tmpfs(path: Path, options: str) -> bool:
    path.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(path)],
                       capture_output=True)
    return r.returncode == 0


@pytest.fixture
def read_only_dir(tmp_path):
    d = tmp_path / "ro"
    if _mount_tmpfs(d, "ro,size=64m"):
        yield d
        subprocess.run(["umount", str(d)], check=True)
    else:  # not root: a folder without write permission does the same for a normal user
        d.chmod(0o555)
        yield d
        d.chmod(0o755)


@pytest.fixture
def full_dir(tmp_path):
    d = tmp_path / "full"
    assert _mount_tmpfs(d, "size=1m"), "mounting a small tmpfs needs root (as in CI)"
    yield d
    subprocess.run(["umount", str(d)], check=True)


def test_read_only_output_folder_fails_before_computation(capsys, read_only_dir):
    err = _err(capsys, [*TINY, "--out", str(read_only_dir / "study")])
    assert "cannot create output folder" in err
    assert "Read-only" in err or "ermission" in err
    assert "trials" not in err


def test_full_output_folder_fails_before_computation(capsys, full_dir):
    err = _err(capsys, [*TINY, "--out", str(full_dir)])
    assert "not enough free space" in err and "MiB" in err
    assert list(full_dir.iterdir()) in ([], [full_dir / "cells"])


def test_tiny_study_prints_where_the_report_is(capsys, tmp_path):
    out = tmp_path / "s"
    assert main(["study", *TINY, "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert f"report:  {out / 'report.html'}" in printed
    assert (out / "report.html").stat().st_size > 10_000
    t = pq.read_table(out / "trials.parquet")
    assert t.num_rows == 35 and set(t["throw_index"].to_pylist()) == set(range(0, 315, 9))


def _cli(*args) -> list[str]:
    return [sys.executable, "-m", "ballcatch", "study", *args]


def test_ctrl_c_keeps_finished_cells_and_resume_matches_a_straight_run(tmp_path):
    # 16 cells in 8 groups of 630 trials: several seconds in one process, so the
    # interrupt lands mid-study even when this test process is slow to be scheduled.
    factors = ["--factors", "noise=0,0.05", "pose=standard", "limits=cyton", "grid=centred",
               "--no-report"]
    straight = tmp_path / "straight"
    assert main(["study", *factors, "--out", str(straight)]) == 0
    out = tmp_path / "interrupted"
    # One worker: cells finish group by group, so the interrupt lands mid-study.
    proc = subprocess.Popen(_cli(*factors, "--workers", "1", "--out", str(out)),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while not store.finished_cells(out) and time.monotonic() < deadline:
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert b"--resume" in err and b"Traceback" not in err
    saved = store.finished_cells(out)
    assert 0 < len(saved) < 16
    for cid in saved:  # every saved cell file is complete and readable
        assert pq.read_table(store.cell_path(out, cid)).num_rows == 315
    assert not (out / "trials.parquet").exists()
    assert [p for p in out.rglob(".tmp-*")] == []
    r = subprocess.run(_cli(*factors, "--resume", "--out", str(out)), capture_output=True,
                       check=True)
    assert f"{len(saved)} of 16 cells already done".encode() in r.stderr
    assert pq.read_table(out / "trials.parquet").equals(pq.read_table(straight / "trials.parquet"))
    summary = pq.read_table(straight / "summary.parquet")
    assert pq.read_table(out / "summary.parquet").equals(summary)
    assert os.path.getsize(out / "summary.csv") == os.path.getsize(straight / "summary.csv")


@pytest.mark.parametrize("argv,expected", [
    (["--preset", "huge"], "unknown preset 'huge'; valid: default, quick, compare, control"),
    (["--quick", "--preset", "compare"], "--quick is --preset quick"),
    (["--factors", "estimator=magic"], "unknown estimator 'magic'; valid: ls, ls-g, rls"),
    (["--factors", "motion=teleport"], "unknown motion 'teleport'; valid: velocity, trapezoid"),
    (["--factors", "drag=golf"], "unknown drag 'golf'; valid: none, tennis, foam"),
])
def test_preset_and_new_factor_errors_are_one_line(capsys, tmp_path, argv, expected):
    err = _err(capsys, [*argv, "--out", str(tmp_path / "o")])
    assert expected in err and err.startswith("ballcatch study: error:")
    assert not (tmp_path / "o").exists()


def test_presets_and_factor_overrides_make_the_designs():
    import argparse

    from ballcatch.cli.study import design_from_args, register

    sub = argparse.ArgumentParser().add_subparsers()
    register(sub)
    parse = sub.choices["study"].parse_args
    d = design_from_args(parse(["--preset", "compare"]))
    assert d.n_cells == 288 and d.level("estimator") == ("ls", "kf", "by-condition")
    assert d.level("strategy") == ("fixed-height", "closest-point", "time-aware", "uncertain")
    assert d.level("drag") == ("none", "tennis") and d.level("noise") == (0.0, 0.01, 0.025)
    assert design_from_args(parse(["--quick"])) == design_from_args(parse(["--preset", "quick"]))
    d = design_from_args(parse(["--preset", "control", "--factors", "motion=ruckig",
                                "estimator=kf,ls", "drag=tennis"]))
    assert d.level("motion") == ("ruckig",) and d.level("estimator") == ("ls", "kf")
    assert d.level("drag") == ("tennis",) and d.level("timing") == ("at-once",)
    assert d.n_cells == 2 * 1 * 2 * 2 * 2


def test_an_empty_out_and_a_folder_owned_by_a_live_run_are_refused(capsys, tmp_path):
    assert "must be named" in _err(capsys, ["--out", "", *TINY])
    owned = tmp_path / "owned"
    owned.mkdir()
    (owned / store.LOCK).write_text(f"{os.getppid()}\n")  # the test runner's parent lives
    assert main(["study", "--out", str(owned), *TINY, "--no-report"]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]  # after the plan line: one error
    assert err.startswith("ballcatch study: error:") and "in use by another study run" in err
    assert not (owned / "trials.parquet").exists()


def test_resume_after_the_manifest_is_lost_or_garbage_recomputes_other_seeds(capsys, tmp_path):
    out = tmp_path / "r"
    assert main(["study", "--out", str(out), *TINY, "--no-report", "--seed", "1"]) == 0
    one = pq.read_table(out / "trials.parquet")
    (out / "study.json").write_text("{garbage")
    assert main(["study", "--out", str(out), *TINY, "--no-report", "--resume"]) == 0
    err = capsys.readouterr().err
    assert "recomputing 1 saved cells" in err
    zero = pq.read_table(out / "trials.parquet")
    assert set(zero["seed"].to_pylist()).isdisjoint(one["seed"].to_pylist())  # seed-0 trials
    fresh = tmp_path / "fresh"
    assert main(["study", "--out", str(fresh), *TINY, "--no-report"]) == 0
    assert zero.equals(pq.read_table(fresh / "trials.parquet"))
