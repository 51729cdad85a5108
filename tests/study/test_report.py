"""The report: self-contained HTML that headless Chromium renders without console errors
(every figure and the 3D replay), offline, with the headline numbers of the summary."""

from __future__ import annotations

import base64
import json
import re
import shutil
import subprocess
import tempfile
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from ballcatch.robot import CYTON_3DOF, forward
from ballcatch.study import figures
from ballcatch.study.replay import replay_payload

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def _chromium(*args) -> subprocess.CompletedProcess:
    with tempfile.TemporaryDirectory() as profile:
        return subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={profile}", *args],
                              capture_output=True, text=True, timeout=120)


def _png_pixels(path: Path) -> np.ndarray:
    from PIL import Image  # Pillow comes with matplotlib

    with Image.open(path) as im:
        return np.asarray(im.convert("RGB")).astype(int)


@pytest.fixture(scope="module")
def report(small_study):
    res, _, _ = small_study
    return res.report, res.report.read_text()


def test_report_is_self_contained_and_offline(report):
    _, text = report
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:|//)""", text)
    assert "<link" not in text and "@import" not in text
    imgs = re.findall(r'src="data:image/png;base64,([^"]+)"', text)
    assert len(imgs) == 4  # overview, feasibility, one block of maps and of histograms
    for b64 in imgs:
        assert base64.b64decode(b64)[:8] == b"\x89PNG\r\n\x1a\n"
    assert "function armPoints" in text  # the viewer is inlined


def test_headline_table_shows_the_summary_numbers(report, small_study):
    _, text = report
    _, _, summary = small_study
    for row in summary.to_pylist():
        if row["noise"] in (0.0, 0.025):
            assert (f"{row['caught']} / {row['feasible']} / {row['feasible_delayed']} / "
                    f"{row['trials']}") in text


@pytest.mark.browser
def test_chromium_renders_every_figure_and_the_replay_without_console_errors(report, tmp_path):
    path, _ = report
    shot = tmp_path / "shot.png"
    r = _chromium("--enable-logging=stderr", "--v=0", f"--screenshot={shot}",
                  "--window-size=1280,1600", "--virtual-time-budget=4000", path.as_uri())
    assert r.returncode == 0, r.stderr[-2000:]
    console = [ln for ln in r.stderr.splitlines() if "CONSOLE" in ln]
    assert console == [], console  # the page logs nothing: any console line is an error
    pixels = _png_pixels(shot)[::4, ::4]
    assert pixels.shape[0] >= 300
    ink = np.any(pixels < 200, axis=-1).mean()
    colours = len({tuple(p) for p in pixels.reshape(-1, 3)[::7]})
    assert ink > 0.03 and colours > 20  # text, tables and figures, not a blank page
    dom = _chromium("--dump-dom", "--virtual-time-budget=4000", path.as_uri()).stdout
    n_img = len(re.findall(r"<img ", dom))
    assert f'data-images="{n_img}/{n_img}"' in dom  # every figure decoded
    frames = int(re.search(r'data-replay-frames="(\d+)"', dom).group(1))
    ink_px = int(re.search(r'data-replay-pixels="(\d+)"', dom).group(1))
    assert frames > 20 and ink_px > 5000  # the 3D replay drew the scene
    assert not re.search(r"<html[^>]*data-js-error", dom)


def test_replay_reruns_match_the_table_and_carry_the_logs(report):
    _, text = report
    m = re.search(r"<script id='replay-data' type='application/json'>(.*?)</script>", text, re.S)
    data = json.loads(m.group(1))
    assert 2 <= len(data["trials"]) <= 8
    assert any(t["caught"] for t in data["trials"])
    for t in data["trials"]:
        assert t["matches_table"]
        k = len(t["t"])
        assert np.array(t["q"]).shape == (k, 3) and np.array(t["coef"]).shape == (k, 3, 3)
        np.testing.assert_allclose(np.array(t["t"])[1:] - np.array(t["t"])[:-1],
                                   np.round(1000 / 30) / 1000, atol=1.5e-3)


def test_viewer_forward_kinematics_equals_the_library(tmp_path):
    node = shutil.which("node")
    assert node, "Node.js is part of this machine kind"
    js = resources.files("ballcatch.study").joinpath("assets/replay.js")
    rng = np.random.default_rng(4)
    q = rng.uniform(CYTON_3DOF.q_min, CYTON_3DOF.q_max, (25, 3))
    arm = {"L1": CYTON_3DOF.L1, "L2": CYTON_3DOF.L2, "L3": CYTON_3DOF.L3}
    coef = [[1.0, 0.5, 0.0], [4.0, -4.0, 0.0], [0.2, 5.0, -4.905]]
    script = (f"const m = require({json.dumps(str(js))});"
              f"const q = {json.dumps(q.tolist())}; const arm = {json.dumps(arm)};"
              f"const pp = m.predictedPath({json.dumps(coef)}, 0.1, 0.1, 2.1, 20);"
              "console.log(JSON.stringify({ee: q.map(x => m.armPoints(arm, x)), pp: pp}));")
    out = json.loads(subprocess.run([node, "-e", script], capture_output=True, text=True,
                                    check=True).stdout)
    pts = np.array(out["ee"])
    np.testing.assert_allclose(pts[:, 3], forward(CYTON_3DOF, q), atol=1e-12)
    np.testing.assert_allclose(pts[:, 1], [[0, 0, CYTON_3DOF.L1]] * 25, atol=1e-15)
    elbow_len = np.linalg.norm(pts[:, 2] - pts[:, 1], axis=1)
    np.testing.assert_allclose(elbow_len, CYTON_3DOF.L2, atol=1e-12)
    pp = np.array(out["pp"])  # tau = 0, 0.1, ...: stops at the first point below the floor
    tau = np.arange(len(pp)) * 0.1
    np.testing.assert_allclose(pp[:, 2], 0.2 + 5.0 * tau - 4.905 * tau**2, atol=1e-12)
    assert pp[-1, 2] < 0 <= pp[-2, 2] and len(pp) == 12


def test_outcome_colours_and_histogram_bins():
    ix, iy = np.array([0, 1, 2, 14]), np.array([0, 0, 20, 20])
    caught = np.array([True, False, False, False])
    dmin = np.array([0.0, 0.05, 0.2, 0.0999])
    img = figures.outcome_image(ix, iy, caught, dmin)
    assert tuple(img[0, 0]) == figures.GREEN and tuple(img[0, 1]) == figures.BLUE
    assert tuple(img[20, 2]) == figures.RED and tuple(img[20, 14]) == figures.BLUE
    assert tuple(img[5, 5]) == (1.0, 1.0, 1.0)  # no throw there
    c = figures.histogram_counts(np.array([True, True, False, False, False, False]),
                                 np.array([0.0, 0.0, 0.049, 0.05, 0.26, 3.0]))
    assert c.tolist() == [2, 1, 1, 0, 0, 0, 1, 0, 0, 0, 0, 1]
    assert figures.histogram_categories()[:3] == ["caught", "0–5", "5–10"]


def test_replay_payload_of_no_trials_is_valid_json():
    p = replay_payload([])
    assert p["trials"] == [] and p["arm"]["L2"] == CYTON_3DOF.L2
    assert json.loads(json.dumps(p, allow_nan=False)) == json.loads(json.dumps(p))


@pytest.fixture(scope="module")
def tiny_compare(tmp_path_factory):
    """A tiny compare-preset run (every 35th throw, one noise level and rate)."""
    from ballcatch.cli.main import main as cli

    out = tmp_path_factory.mktemp("compare")
    argv = ["study", "--preset", "compare", "--factors", "noise=0", "rate=120",
            "strategy=closest-point,time-aware",
            "--throw-stride", "35", "--out", str(out)]
    assert cli(argv) == 0
    import pyarrow.parquet as pq

    return (out / "report.html").read_text(), pq.read_table(out / "summary.parquet").to_pylist()


def _html_rows(fragment: str) -> list[list[str]]:
    return [re.findall(r"<t[dh][^>]*>(.*?)</t[dh]>", tr)
            for tr in re.findall(r"<tr>(.*?)</tr>", fragment)]


def test_ranking_section_matches_the_summary_table(tiny_compare):
    text, rows = tiny_compare
    assert "<h2>Ranking</h2>" in text
    overall = re.search(r"<div data-ranking='overall'>(.*?)</div>", text).group(1)
    table = _html_rows(overall)[1:]
    # Series shown compactly: strategy/timing/estimator (motion has one level here).
    totals: dict[str, list[int]] = {}
    for r in rows:
        key = f"{r['strategy']}/{r['timing']}/{r['estimator']}"
        t = totals.setdefault(key, [0, 0, 0, 0])
        for j, k in enumerate(("caught", "feasible", "feasible_delayed", "trials")):
            t[j] += r[k]
    assert len(table) == len(totals) == 2 * 2 * 3  # strategy x timing x estimator
    caught_order = []
    for rank, label, caught, feas, feas_d, informable, total, eff in table:
        assert [int(caught), int(feas), int(feas_d), int(total)] == totals[label]
        # Noise-free, the information bound is the delay-feasible count.
        assert float(informable) == pytest.approx(int(feas_d), abs=0.05)
        assert eff == (f"{100 * int(caught) / int(feas):.1f}%" if int(feas) else "n/a")
        caught_order.append(int(caught))
        assert int(rank) == 1 + sum(v[0] > int(caught) for v in totals.values())
    assert caught_order == sorted(caught_order, reverse=True)
    assert sum(caught_order) > 0
    # One ranking per (drag, noise, rate): drag none and tennis.
    assert "drag none, σ = 0 m, 120 Hz" in text and "drag tennis, σ = 0 m, 120 Hz" in text
    # Headline tables: one per drag level, one row per series, with the delayed bound.
    assert text.count("<h2>Headline: Cyton limits") == 2
    for r in rows:
        assert (f"{r['caught']} / {r['feasible']} / {r['feasible_delayed']} / "
                f"{r['trials']}") in text
    assert all(r["feasible_delayed"] <= r["feasible"] for r in rows)
    assert all(r["caught_infeasible_delayed"] == 0 for r in rows)


def test_series_labels_omit_factors_with_one_level():
    from ballcatch.study.tables import series_label, series_list, varying_series_factors

    base = {"strategy": "closest-point", "timing": "at-once", "estimator": "ls",
            "motion": "velocity"}
    rows = [base, {**base, "motion": "ruckig"}, {**base, "strategy": "time-aware"}]
    vary = varying_series_factors(rows)
    assert vary == ("strategy", "motion")
    assert [series_label(k, vary) for k in series_list(rows)] == [
        "closest-point/velocity", "closest-point/ruckig", "time-aware/velocity"]
    assert varying_series_factors([base]) == ("strategy",)
    assert series_label(tuple(base.values())) == "closest-point/at-once/ls/velocity"
