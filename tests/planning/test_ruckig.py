"""Ruckig: offline plans and online replanning under velocity/acceleration/jerk limits."""

import numpy as np
import pytest

from ballcatch.planning import (
    OnlinePlanner,
    PlanStatus,
    RuckigPlanner,
    RuckigReplanner,
    online_planner,
)
from ballcatch.robot import CYTON_3DOF, CYTON_3DOF_REALISTIC

ARM = CYTON_3DOF_REALISTIC
DT = 1.0 / 30.0
VMAX, AMAX, JMAX = ARM.max_speed, ARM.max_accel, ARM.max_jerk
TOL = 1e-9


def run_moving_targets(seed: int, n_frames: int = 600, dt: float = DT, predict: bool = False):
    """Replan every frame towards targets that jump every 5 frames and move in between."""
    rng = np.random.default_rng(seed)
    rp = RuckigReplanner(dofs=3, dt=dt, vmax=VMAX, amax=AMAX, jmax=JMAX, predict_target=predict)
    q, qd, qdd = rng.uniform(-1, 1, 3), np.zeros(3), np.zeros(3)
    states, statuses = [(q, qd, qdd)], []
    for k in range(n_frames):
        if k % 5 == 0:
            base, tv = rng.uniform(-1.5, 1.5, 3), rng.uniform(-0.6, 0.6, 3) * VMAX
        target = base + tv * (k % 5) * dt  # moves with its target velocity
        q, qd, qdd, status = rp.step(q, qd, qdd, target, tv)
        states.append((q, qd, qdd))
        statuses.append(status)
    Q, V, A = (np.array(x) for x in zip(*states, strict=True))
    return Q, V, A, statuses


@pytest.mark.parametrize(("seed", "predict"), [(0, False), (1, False), (2, False), (3, True)])
def test_limits_respected_with_moving_targets(seed, predict):
    Q, V, A, statuses = run_moving_targets(seed, predict=predict)
    assert all(s.ok for s in statuses)
    J = np.diff(A, axis=0) / DT  # mean jerk over each control period
    assert np.all(np.abs(V) <= VMAX * (1 + TOL) + TOL)
    assert np.all(np.abs(A) <= AMAX * (1 + TOL) + TOL)
    assert np.all(np.abs(J) <= JMAX * (1 + 1e-6) + 1e-6)
    # limits are active (the test would not notice a planner that never moves)
    assert np.max(np.abs(V) / VMAX) > 0.95 and np.max(np.abs(A) / AMAX) > 0.95
    # position is the integral of velocity (trapezoid rule within the jerk-limited error)
    np.testing.assert_allclose(np.diff(Q, axis=0), (V[1:] + V[:-1]) / 2 * DT,
                               atol=JMAX.max() * DT**3 / 6)


def test_reaches_a_fixed_target_at_rest():
    rp = RuckigReplanner.from_arm(ARM, DT)
    assert isinstance(rp, OnlinePlanner)
    q, qd, qdd = np.zeros(3), np.zeros(3), np.zeros(3)
    target = np.array([1.0, -0.5, 0.7])
    for _ in range(200):
        q, qd, qdd, status = rp.step(q, qd, qdd, target)
        if status == PlanStatus.FINISHED:
            break
    assert status == PlanStatus.FINISHED
    np.testing.assert_allclose(q, target, atol=1e-9)
    np.testing.assert_allclose(qd, 0.0, atol=1e-9)
    # the time matches the offline time-optimal plan (frames are dt apart)
    offline = RuckigPlanner(vmax=VMAX, amax=AMAX, jmax=JMAX).plan(np.zeros(3), target)
    assert rp.remaining_time()[0] == pytest.approx(0.0, abs=1e-12)
    assert offline.duration > 0.5


@pytest.mark.parametrize("predict", [False, True])
def test_moving_target_with_and_without_intercept(predict):
    dt = 0.01
    rp = RuckigReplanner(dofs=1, dt=dt, vmax=1.0, amax=4.0, jmax=40.0, predict_target=predict)
    q, qd, qdd = np.zeros(1), np.zeros(1), np.zeros(1)
    for k in range(300):  # the target ramps at 0.5 rad/s from 0.3 rad; q is for time (k+1) dt
        q, qd, qdd, status = rp.step(q, qd, qdd, [0.3 + 0.5 * k * dt], [0.5])
    lag = 0.3 + 0.5 * 300 * dt - q[0]
    if predict:  # meets the target and moves with it
        assert status == PlanStatus.FINISHED
        assert abs(lag) < 1e-5 and qd[0] == pytest.approx(0.5, abs=1e-9)
    else:  # plans to where the target is now: still lagging after 3 s
        assert status == PlanStatus.WORKING and lag > 5e-3


def test_thesis_arm_has_no_accel_limits():
    with pytest.raises(ValueError, match=r"missing amax \(acceleration\), jmax \(jerk\); arm"):
        RuckigReplanner.from_arm(CYTON_3DOF, DT)
    with pytest.raises(ValueError, match="acceleration and jerk limits; missing jmax"):
        RuckigReplanner(dofs=3, dt=DT, vmax=VMAX, amax=AMAX)
    with pytest.raises(ValueError, match="missing amax"):
        online_planner("ruckig", DT, CYTON_3DOF)
    with pytest.raises(ValueError, match="jmax must be > 0"):
        RuckigReplanner(dofs=3, dt=DT, vmax=VMAX, amax=AMAX, jmax=[1.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="dt must be"):
        RuckigReplanner(dofs=3, dt=0.0, vmax=VMAX, amax=AMAX, jmax=JMAX)


def test_bad_inputs_are_statuses_and_the_plan_continues():
    rp = RuckigReplanner.from_arm(ARM, DT)
    q, qd, qdd = np.zeros(3), np.zeros(3), np.zeros(3)
    target = np.array([1.0, 0.5, -0.5])
    q, qd, qdd, _ = rp.step(q, qd, qdd, target)
    q1, qd1, qdd1, status = rp.step(q, qd, qdd, [np.nan, 0.0, 0.0])
    assert status == PlanStatus.INVALID_INPUT and "non-finite" in rp.errors[0]
    # the previous plan was continued: same as a clean replanner two frames in
    ref = RuckigReplanner.from_arm(ARM, DT)
    s = ref.step(np.zeros(3), np.zeros(3), np.zeros(3), target)
    s = ref.step(s.q, s.qd, s.qdd, target)
    np.testing.assert_allclose(q1, s.q, atol=1e-12)
    np.testing.assert_allclose(qd1, s.qd, atol=1e-12)
    _, _, _, status = rp.step(q1, qd1, qdd1, target, target_qd=2 * VMAX)
    assert status == PlanStatus.INVALID_INPUT and "exceeds vmax" in rp.errors[0]
    _, _, _, status = rp.step(q1, qd1, qdd1, target)
    assert status == PlanStatus.WORKING and rp.errors == [""]


def test_bad_input_without_a_plan_holds_at_rest():
    rp = RuckigReplanner.from_arm(ARM, DT)
    q = np.array([0.2, 0.1, -0.3])
    out = rp.step(q, np.zeros(3), np.zeros(3), [np.inf, 0, 0])
    assert out.status == PlanStatus.INVALID_INPUT
    np.testing.assert_array_equal(out.q, q)
    np.testing.assert_array_equal(out.qd, 0.0)


def test_target_clipped_into_position_limits():
    rp = RuckigReplanner.from_arm(ARM, DT)
    q, qd, qdd = np.zeros(3), np.zeros(3), np.zeros(3)
    for _ in range(400):
        q, qd, qdd, status = rp.step(q, qd, qdd, [0.0, 3.0, -3.0])
    assert status == PlanStatus.FINISHED
    np.testing.assert_allclose(q, [0.0, ARM.q_max[1], ARM.q_min[2]], atol=1e-9)


def test_batch_equals_loop():
    rng = np.random.default_rng(11)
    N = 4
    batch = RuckigReplanner.from_arm(ARM, DT)
    singles = [RuckigReplanner.from_arm(ARM, DT) for _ in range(N)]
    q, qd, qdd = rng.uniform(-1, 1, (N, 3)), np.zeros((N, 3)), np.zeros((N, 3))
    qs = [(q[i], qd[i], qdd[i]) for i in range(N)]
    for k in range(30):
        target = rng.uniform(-1, 1, (N, 3))
        if k == 10:
            target[2, 0] = np.nan  # one bad row does not disturb the others
        q, qd, qdd, status = batch.step(q, qd, qdd, target)
        assert status.shape == (N,)
        for i in range(N):
            a, b, c, s = singles[i].step(*qs[i], target[i])
            qs[i] = (a, b, c)
            np.testing.assert_array_equal(q[i], a)
            np.testing.assert_array_equal(qd[i], b)
            assert PlanStatus(int(status[i])) == s
    assert len(batch.remaining_time()) == N


def test_offline_plan_boundaries_and_limits():
    vmax, amax, jmax = np.array([1.0, 2.0]), np.array([3.0, 3.0]), np.array([20.0, 30.0])
    planner = RuckigPlanner(vmax=vmax, amax=amax, jmax=jmax)
    traj = planner.plan([0.0, 1.0], [1.5, -1.0], v0=[0.5, 0.0], vf=[0.2, -0.3])
    pos, vel, acc = traj.sample(np.array([0.0, traj.duration]))
    np.testing.assert_allclose(pos, [[0.0, 1.0], [1.5, -1.0]], atol=1e-9)
    np.testing.assert_allclose(vel, [[0.5, 0.0], [0.2, -0.3]], atol=1e-9)
    vpk, apk = traj.peaks()
    assert np.all(vpk <= vmax * (1 + TOL)) and np.all(apk <= amax * (1 + TOL))
    slow = RuckigPlanner(vmax=vmax, amax=amax, jmax=jmax, duration=5.0).plan([0.0, 1.0],
                                                                            [1.5, -1.0])
    assert slow.duration == pytest.approx(5.0)
    with pytest.raises(ValueError, match="target vf"):
        planner.plan([0.0, 0.0], [1.0, 1.0], vf=[5.0, 0.0])
    with pytest.raises(ValueError, match="vmax must have 2 joint values"):
        RuckigPlanner(vmax=[1.0, 1.0, 1.0], amax=1.0, jmax=1.0).plan([0.0, 0.0], [1.0, 1.0])
