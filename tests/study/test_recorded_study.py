"""The study over a recorded throw set: catches read against each flight's feasibility."""

import dataclasses
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from ballcatch.cli.main import main
from ballcatch.pipeline import FrameClock
from ballcatch.robot import CYTON_3DOF, poses
from ballcatch.robot.kinematics import forward
from ballcatch.sim.recorded import recorded_trial
from ballcatch.strategies.interception import reach_times
from ballcatch.study.recorded import (
    first_prediction_time,
    flight_feasible,
    replay_study,
)

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "sim"))
from test_recorded_replay import _recorded_set  # noqa: E402

ARM = CYTON_3DOF
Q0 = poses(CYTON_3DOF)["standard"]
STEP = 1e-3


def _steps(trial):
    """The simulator's 1 ms instants up to the last recorded sample, and the true ball there."""
    ts = np.arange(0.0, trial.tau[-1] - 1e-9, STEP)
    return ts, trial.truth(ts)


def test_first_prediction_is_the_frame_that_delivers_the_kth_sample():
    trial = recorded_trial(_recorded_set(), 0)
    clock = FrameClock(trial.rate)
    frames = np.array([clock.frame_time(k) for k in range(20)])
    for name, k in (("ls", 3), ("kf", 4), ("kf-q0", 4)):
        t = first_prediction_time(trial, name)
        # the first frame at or after the k-th sample's own time (as the measurement hook)
        assert t == frames[np.argmax(frames >= trial.tau[k - 1] - 1e-9)]
        assert 0.0 <= t - trial.tau[k - 1] < 1.0 / trial.rate + STEP
    short = dataclasses.replace(trial, tau=trial.tau[:3], samples=trial.samples[:3])
    assert first_prediction_time(short, "ls") < np.inf
    assert first_prediction_time(short, "kf") == np.inf  # never four samples
    assert flight_feasible(short, Q0, np.inf) is False


def test_feasibility_against_independent_sufficient_conditions():
    """Feasible when the IK of a path point is reachable in time (the strategies' IK);
    infeasible when no end-effector speed bound lets the hand meet the ball at all."""
    trial = recorded_trial(_recorded_set(), 0)
    ts, ball = _steps(trial)
    ms = ARM.max_speed
    t_reach, _ = reach_times(ARM, ball[None], Q0[None], ms[None])
    slack = ts - t_reach[0]  # inf reach time: -inf slack
    d_ok = float(np.max(slack))  # leaving at d_ok the arm is exactly on the path in time
    assert 0.1 < d_ok < ts[-1]
    for d in (0.0, 0.5 * d_ok, d_ok - 2 * STEP):
        assert flight_feasible(trial, Q0, d)
    # |ẋ_ee| <= Σ_i |∂x/∂q_i| q̇max_i, each lever at most its distance to the hand
    v_max = (ms[0] + ms[1]) * (ARM.L2 + ARM.L3) + ms[2] * ARM.L3
    gap = np.linalg.norm(ball - forward(ARM, Q0), axis=1) - 0.01  # capture radius
    tall = np.arange(0.0, 3.0, STEP)
    far = tall[[bool(np.all(gap > v_max * np.maximum(ts - d, 0.0) + 1e-9)) for d in tall]]
    d_no = float(far[0])  # from here on the hand cannot meet the ball (before tau[-1])
    fall = trial.truth(np.arange(trial.tau[-1], trial.tau[-1] + 1.0, STEP))
    assert fall[:, 2].min() < 0  # ... and the ball lands within the second after the data
    later = np.arange(ts[-1], ts[-1] + 1.0, STEP)
    gap2 = np.linalg.norm(fall - forward(ARM, Q0), axis=1) - 0.01
    d_no = max(d_no, float(np.max(later - gap2 / v_max)))
    assert d_ok < d_no
    for d in (d_no + STEP, d_no + 0.2):
        assert not flight_feasible(trial, Q0, d)


def test_no_catch_of_a_flight_the_bound_calls_infeasible():
    rec = _recorded_set()
    rows = replay_study(rec, [("time-aware", "at-once", "ls"), ("closest-point", "at-once", "kf"),
                              ("time-aware", "at-once", "auto")])
    trial = recorded_trial(rec, 0)
    for r in rows:
        assert r.caught_infeasible == 0
        assert r.n_caught <= r.n_feasible_delayed <= r.n_feasible <= r.n_flights == 1
        assert r.n_feasible_delayed == int(
            flight_feasible(trial, Q0, first_prediction_time(trial, r.estimator)))
        assert r.n_caught == sum(r.caught)
    assert any(r.n_caught for r in rows)  # the synthetic flight is catchable and caught


def test_cli_prints_feasible_beside_caught(tmp_path, capsys):
    out = tmp_path / "set.npz"
    _recorded_set().save(out)
    assert main(["throws", "study", str(out), "--strategies", "time-aware", "--estimators",
                 "ls", "--json"]) == 0
    (row,) = json.loads(capsys.readouterr().out)
    assert row["n_feasible"] == 1 and row["n_feasible_delayed"] == 1
    assert row["caught_infeasible"] == 0
    assert main(["throws", "study", str(out), "--strategies", "time-aware",
                 "--estimators", "ls"]) == 0
    assert "(feasible 1, 1 from the first prediction)" in capsys.readouterr().out


def test_empty_set_is_a_clear_error():
    rec = _recorded_set()
    empty = dataclasses.replace(rec, **{f.name: getattr(rec, f.name)[:0]
                                        for f in dataclasses.fields(rec)})
    with pytest.raises(ValueError, match="no flights"):
        replay_study(empty, [("time-aware", "at-once", "ls")])
