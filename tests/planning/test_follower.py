"""PlanFollower: offline planners played in a control loop."""

import numpy as np
import pytest

from ballcatch.planning import (
    OnlinePlanner,
    PlanFollower,
    PlanStatus,
    QuinticPlanner,
    TrapezoidPlanner,
    online_planner,
)
from ballcatch.robot import CYTON_3DOF, CYTON_3DOF_REALISTIC

DT = 0.01
Z = np.zeros(3)


def test_plays_the_offline_plan_exactly():
    planner = TrapezoidPlanner(vmax=[1.0, 1.0, 1.0], amax=[4.0, 4.0, 4.0])
    target = np.array([0.5, -0.3, 0.8])
    offline = planner.plan(Z, target)
    f = PlanFollower(planner, dt=DT)
    assert isinstance(f, OnlinePlanner)
    q = Z
    for k in range(1, 200):
        q, qd, qdd, status = f.step(q, Z, Z, target)
        p, v, _ = offline.sample(np.array([k * DT]))
        np.testing.assert_allclose(q, p[0], atol=1e-12)
        np.testing.assert_allclose(qd, v[0], atol=1e-12)
        if status == PlanStatus.FINISHED:
            break
    assert status == PlanStatus.FINISHED and k * DT >= offline.duration
    np.testing.assert_allclose(q, target, atol=1e-12)


def test_rest_to_rest_planner_finishes_before_the_new_target():
    f = online_planner("trapezoid", DT, CYTON_3DOF_REALISTIC)
    first, second = np.array([0.3, 0.0, 0.0]), np.array([-0.3, 0.2, 0.1])
    q, qd, qdd, _ = f.step(Z, Z, Z, first)
    duration = f.trajectory.duration
    seen = []
    for _ in range(int(duration / DT) + 120):
        q, qd, qdd, status = f.step(q, qd, qdd, second)
        seen.append(q.copy())
    # the first motion was completed (q1 reached 0.3) before heading to the second target
    assert max(s[0] for s in seen) == pytest.approx(0.3, abs=1e-12)
    assert status == PlanStatus.FINISHED
    np.testing.assert_allclose(q, second, atol=1e-12)


def test_quintic_replans_from_the_current_state():
    f = PlanFollower(QuinticPlanner(vmax=[1.0, 1.0, 1.0], amax=[3.0, 3.0, 3.0]), dt=DT)
    q, qd, qdd, _ = f.step(Z, Z, Z, [1.0, 0.0, 0.0])
    traj = []
    for k in range(300):
        target = [1.0, 0.0, 0.0] if k < 20 else [0.2, 0.4, -0.2]
        q, qd, qdd, status = f.step(q, qd, qdd, target)
        traj.append((q, qd))
    Q = np.array([t[0] for t in traj])
    V = np.array([t[1] for t in traj])
    # no jump at the replan: steps bounded by vmax * dt, velocity steps by amax * dt
    assert np.all(np.abs(np.diff(Q, axis=0)) <= 1.0 * DT * (1 + 1e-6))
    assert np.all(np.abs(np.diff(V, axis=0)) <= 3.0 * DT * (1 + 1e-6))
    assert status == PlanStatus.FINISHED
    np.testing.assert_allclose(q, [0.2, 0.4, -0.2], atol=1e-9)


def test_invalid_target_keeps_playing():
    f = online_planner("linear", DT, CYTON_3DOF)
    s1 = f.step(Z, Z, Z, [0.5, 0.0, 0.0])
    s2 = f.step(s1.q, s1.qd, s1.qdd, [np.nan, 0.0, 0.0])
    assert s2.status == PlanStatus.INVALID_INPUT
    np.testing.assert_allclose(s2.q[0], 2 * DT * CYTON_3DOF.max_speed[0], rtol=1e-12)


def test_follower_needs_limits():
    with pytest.raises(ValueError, match="missing amax"):
        online_planner("trapezoid", DT, CYTON_3DOF)
