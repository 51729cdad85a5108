"""The command line: values in JSON, figures written, one-line errors with exit code 2."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from ballcatch.cli.main import main
from ballcatch.robot import CYTON_3DOF, forward, manipulability_optimum


def run_json(capsys, *argv):
    assert main(list(argv) + ["--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_robot_json(capsys):
    d = run_json(capsys, "robot")
    q2, q3, w = manipulability_optimum(CYTON_3DOF)
    assert d["manipulability_optimum"]["w_m3"] == pytest.approx(w)
    assert d["poses"]["standard"]["q_deg"] == pytest.approx([0, -10, -30])
    assert d["poses"]["standard"]["end_effector_m"] == pytest.approx(
        [0, 0.261513, 0.676637], abs=1e-6)
    assert d["poses"]["manipulability"]["q_deg"] == pytest.approx(
        [0, -math.degrees(q2), -math.degrees(q3)])
    assert d["limits"]["cyton"]["max_speed_deg_s"] == pytest.approx([75, 75, 65])
    assert len(d["cyton_joints"]) == 7


def test_throws_json(capsys):
    d = run_json(capsys, "throws")
    assert d["count"] == 315
    assert d["theta_deg"] == pytest.approx([44.1725, 58.5492], abs=1e-3)
    d2 = run_json(capsys, "throws", "--y-range", "-0.7", "1.3")
    assert d2["v0_m_s"][1] < d["v0_m_s"][1]


def test_simulate_json_and_plot(capsys, tmp_path):
    png = tmp_path / "trial.png"
    d = run_json(capsys, "simulate", "--strategy", "fixed-height", "--height", "0.1773",
                 "--pose", "manipulability", "--landing", "0", "0.3", "--plot", str(png))
    for key in ("caught", "min_distance", "min_distance_time", "catch_time", "action_count",
                "catch_rule"):
        assert key in d
    assert d["caught"] is True and d["catch_rule"] == "continuous"
    assert 0.9 < d["catch_time"] < 1.0
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    d = run_json(capsys, "simulate", "--throw", "6", "50", "90", "--noise", "0.05", "--seed", "3")
    assert d["throw"]["v0_m_s"] == pytest.approx(6.0)
    assert d["catch_time"] is None or isinstance(d["catch_time"], float)
    assert np.isfinite(d["min_distance"])


@pytest.mark.parametrize("argv, needle", [
    (["simulate", "--strategy", "nope"], "valid: fixed-height, closest-point"),
    (["simulate", "--rate", "0"], "--rate"),
    (["simulate", "--noise", "nan"], "finite"),
    (["simulate", "--landing", "1"], "--landing"),
    (["simulate", "--drop", "1.5"], "--drop"),
    (["simulate", "--throw", "-3", "40", "90"], "speed"),
    (["simulate", "--plot", "/nonexistent-dir/x.png"], "does not exist"),
    (["throws", "--y-range", "1", "-1"], "LO < HI"),
    (["throws", "--y-range", "0", "1e300"], "within ±100 m"),  # overflowed to inf m/s
    (["robot", "--bogus"], "unrecognized"),
])
def test_bad_input_is_one_line_exit_2(argv, needle):
    p = subprocess.run([sys.executable, "-m", "ballcatch", *argv], capture_output=True, text=True)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], p.stderr
    assert "Traceback" not in p.stderr


def test_end_effector_matches_library():
    assert forward(CYTON_3DOF, np.radians([0, -10, -30]))[1] == pytest.approx(0.261513, abs=1e-6)
