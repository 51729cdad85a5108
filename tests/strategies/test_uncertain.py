"""Uncertainty-aware interception: reachable choices, hysteresis, no hold on an uncertain edge."""

import numpy as np
import pytest

from ballcatch.estimation import LeastSquares, Prediction
from ballcatch.robot import CYTON_3DOF, STANDARD_POSE, forward, within_limits
from ballcatch.sim import CAPTURE_RADIUS, simulate_batch
from ballcatch.strategies import ArmState, Status, make_strategy
from ballcatch.strategies.uncertain import CAPTURE_RADIUS as STRATEGY_RADIUS
from ballcatch.study.conditions import limit_arm, pose_q, sim_config, start_delay
from ballcatch.study.execute import cell_batch
from ballcatch.study.feasibility import feasibility
from ballcatch.throws import landing_grid, position

ARM = CYTON_3DOF


def _prediction(ts, n_frames=4, rate=30.0):
    est = LeastSquares()
    est.reset(len(ts))
    for k in range(n_frames):
        t = np.full(len(ts), k / rate)
        est.update(t, position(ts.p0, ts.v, t), np.ones(len(ts), bool))
    return est.prediction(), (n_frames - 1) / rate


def test_score_assumes_the_simulators_capture_radius():
    assert STRATEGY_RADIUS == CAPTURE_RADIUS


def test_noise_free_choices_are_on_the_path_and_in_time():
    ts = landing_grid()
    pred, t_now = _prediction(ts)
    q = np.broadcast_to(STANDARD_POSE, (315, 3)).copy()
    ee = forward(ARM, q)
    strat = make_strategy("uncertain")
    strat.reset(315, ARM, 30.0, ee)
    tgt = strat.target(pred, ArmState(q=q, ee=ee), t_now)
    moving = np.nonzero(tgt.status == Status.MOVE)[0]
    assert moving.size > 100
    inside = 0
    for i in moving:
        p = tgt.catch_point[i]
        np.testing.assert_allclose(forward(ARM, tgt.q_goal[i]), p, atol=1e-9)
        assert within_limits(ARM, tgt.q_goal[i])
        on_path = position(ts.p0[i], ts.v[i], tgt.catch_time[i])
        # On the path, or pulled into the reach sphere from a path just outside it.
        gap = np.linalg.norm(on_path - p)
        assert gap <= 0.1 + 1e-9
        inside += gap < 1e-9
    assert inside > 100


def test_hysteresis_keeps_the_anchor_unless_the_best_is_clearly_better():
    strat = make_strategy("uncertain", switch=0.2)
    pts = np.zeros((2, 3, 3))
    pts[:, :, 0] = [0.0, 0.1, 0.2]  # three samples along x
    anchor = np.zeros((2, 3))
    anchor[:, 0] = 0.19  # nearest: the third sample
    prob = np.array([[0.5, 0.3, 0.35], [0.6, 0.3, 0.35]])
    score = prob.copy()
    k, stay = strat._pick(prob, score, pts, anchor, np.array([True, True]))
    # Trial 0: 0.5 - 0.35 <= 0.2 keeps the anchor; trial 1: 0.25 > 0.2 switches.
    np.testing.assert_array_equal(k, [2, 0])
    np.testing.assert_array_equal(stay, [True, False])
    k, _ = strat._pick(prob, score, pts, anchor, np.array([False, False]))
    np.testing.assert_array_equal(k, [0, 0])  # no anchor yet: the best


def _edge_prediction(sd: float, outside: float) -> Prediction:
    """A horizontal path at the shoulder height passing ``outside`` m beyond the reach sphere."""
    coef = np.zeros((1, 3, 3))
    coef[0, 0, 0] = ARM.reach + outside
    coef[0, 1, 0], coef[0, 1, 1] = 2.0, -4.0
    coef[0, 2, 0] = ARM.L1
    cov = np.zeros((1, 3, 3, 3))
    cov[0, :, 0, 0] = sd**2
    return Prediction(coef=coef, t_ref=np.zeros(1), ok=np.ones(1, bool), cov=cov)


def test_moves_towards_a_path_predicted_just_outside_the_workspace():
    q = STANDARD_POSE[None].copy()
    ee = forward(ARM, q)
    pred = _edge_prediction(0.05, 0.02)
    ta = make_strategy("time-aware")
    ta.reset(1, ARM, 30.0, ee)
    assert ta.target(pred, ArmState(q=q, ee=ee), 0.0).status[0] == Status.UNREACHABLE
    un = make_strategy("uncertain")
    un.reset(1, ARM, 30.0, ee)
    tgt = un.target(pred, ArmState(q=q, ee=ee), 0.0)
    assert tgt.status[0] == Status.MOVE
    r = np.linalg.norm(tgt.point[0] - ARM.shoulder)
    assert r == pytest.approx(ARM.reach * (1 - 1e-3), rel=1e-9)
    # Pulled radially in from the path: its distance to the path line is a few cm.
    assert np.hypot(tgt.point[0, 0] - (ARM.reach + 0.02), tgt.point[0, 2] - ARM.L1) < 0.05


@pytest.mark.parametrize("coast", [True, False])
def test_a_frame_without_candidates_keeps_the_last_goal_when_coasting(coast):
    q = STANDARD_POSE[None].copy()
    ee = forward(ARM, q)
    un = make_strategy("uncertain", coast=coast)
    un.reset(1, ARM, 30.0, ee)
    first = un.target(_edge_prediction(0.0, -0.1), ArmState(q=q, ee=ee), 0.0)
    assert first.status[0] == Status.MOVE
    # the next prediction's path lies 1 m outside the workspace: no candidate at all
    gone = un.target(_edge_prediction(0.0, 1.0), ArmState(q=q, ee=ee), 1 / 30)
    if coast:
        assert gone.status[0] == Status.MOVE
        np.testing.assert_array_equal(gone.q_goal, first.q_goal)
        np.testing.assert_array_equal(gone.catch_point, first.catch_point)
        assert gone.catch_time[0] == first.catch_time[0]
    else:
        assert gone.status[0] == Status.UNREACHABLE
        np.testing.assert_array_equal(gone.q_goal, q)  # holds still
    # once the last goal's instant has passed there is nothing left to head for
    late = un.target(_edge_prediction(0.0, 1.0), ArmState(q=q, ee=ee), first.catch_time[0] + 0.01)
    assert late.status[0] == Status.UNREACHABLE


def test_the_outside_tolerance_grows_with_the_radial_sd():
    q = STANDARD_POSE[None].copy()
    ee = forward(ARM, q)
    # 0.16 m outside: beyond max_outside = 0.1 m, within it + 3 radial sd (sd 0.042 m)
    for sigmas, status in ((0.0, Status.UNREACHABLE), (3.0, Status.MOVE)):
        un = make_strategy("uncertain", outside_sigmas=sigmas)
        un.reset(1, ARM, 30.0, ee)
        pred = _edge_prediction(0.03 * np.sqrt(2.0), 0.16)
        assert un.target(pred, ArmState(q=q, ee=ee), 0.0).status[0] == status, sigmas


def test_noise_free_catches_every_delay_feasible_throw_of_a_subset():
    """Seeded subset at 120 Hz with least squares: the strategy attains the delayed bound."""
    from ballcatch.study.design import Cell, cell_id

    rate = 120.0
    ts = landing_grid()
    cfg = sim_config("uncertain", "at-once", rate, "ls")
    f = feasibility(ARM, ts.p0, ts.v, pose_q("standard")[None],
                    limit_arm("cyton").max_speed[None], config=cfg,
                    start_delay=start_delay("ls", rate))
    idx = np.flatnonzero(f.feasible[:, 0])[::12]
    lv = dict(strategy="uncertain", timing="at-once", rate=rate, noise=0.0, pose="standard",
              limits="cyton", grid="centred", estimator="ls", motion="velocity", drag="none")
    res = simulate_batch(cfg, cell_batch(Cell(cell_id(lv), **lv), idx, 0))
    assert idx.size >= 10
    assert np.all(res.caught)


@pytest.mark.parametrize("bad", [{"switch": 1.5}, {"kappa": -1.0}, {"capture_radius": np.nan},
                                 {"max_outside": -0.1}, {"outside_sigmas": -1.0}])
def test_bad_parameters_are_one_line_errors(bad):
    with pytest.raises(ValueError, match="must be"):
        make_strategy("uncertain", **bad)
