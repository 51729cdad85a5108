"""Resilience of the live graph: nodes killed (SIGKILL) and restarted in any order mid-run.

The other nodes must carry on without an error, the arm's JointState stream must
stay within the limits throughout, and once everything is back the graph must
again match the in-process simulator exactly (nothing lasting).
"""

from __future__ import annotations

import re
import time

import numpy as np
import pytest

from ballcatch.robot import CYTON_3DOF, STANDARD_POSE
from ballcatch.ros.runner import GraphConfig, LiveGraph
from ballcatch.sim import SimConfig, simulate_trial
from ballcatch.throws import throw_to

pytestmark = pytest.mark.ros

ARM = CYTON_3DOF
ROLES = ("planning", "catch_monitor", "ik", "estimation", "ball_source")
#: rospy reports a dropped peer at WARN level (with the socket's traceback) and retries;
#: anything at ERROR level, or an exception escaping a thread, is an error.
ERROR = re.compile(r"\[ERROR\]|^Exception in thread|^Traceback", re.MULTILINE)


def check_stream(t_ns, q, qd):
    assert np.all(np.isfinite(q)) and np.all(np.isfinite(qd))
    assert np.all(q >= ARM.q_min) and np.all(q <= ARM.q_max)
    assert np.all(np.abs(qd) <= ARM.max_speed)
    order = np.argsort(t_ns, kind="stable")
    qq, dt = q[order], np.diff(t_ns[order]) * 1e-9
    restart = np.all(qq[1:] == STANDARD_POSE, axis=1)  # resets and restarts of the arm
    ok = (dt > 0) & ~restart
    speed = np.abs(np.diff(qq, axis=0))[ok] / dt[ok, None]
    assert np.all(speed <= ARM.max_speed * (1 + 1e-6) + 1e-6)


def test_nodes_die_and_restart_in_any_order(roscore, rosnode, tmp_path):
    rng = np.random.default_rng(2024)
    th = throw_to((0.1, -0.1))
    rec = simulate_trial(SimConfig(), th.p0[0], th.v[0], q0=STANDARD_POSE)
    with LiveGraph(GraphConfig(), tmp_path) as graph:
        killed_any = set()
        for n_kill in (2, 3, len(ROLES)):
            graph.request(th.p0[0], th.v[0], q0=STANDARD_POSE, noise=0.02, seed=int(n_kill))
            time.sleep(float(rng.uniform(0.3, 0.9)))  # mid-throw (or in its lead)
            victims = [ROLES[i] for i in rng.permutation(len(ROLES))[:n_kill]]
            for role in victims:
                graph.kill_node(role)
                time.sleep(float(rng.uniform(0.0, 0.3)))
            killed_any |= set(victims)
            pids = {}
            for role in rng.permutation(victims):
                pids[str(role)] = graph.start_node(str(role)).pid
                time.sleep(float(rng.uniform(0.0, 0.3)))
            graph.wait_ready(pids=pids)
            assert graph.dead() == {}
        assert killed_any == set(ROLES)
        out = graph.throw(th.p0[0], th.v[0], q0=STANDARD_POSE)
        diff = np.abs(out.q_at(rec.logs["t"]) - rec.logs["q"]).max()
        assert diff < 1e-6
        assert out.result["caught"] is True and rec.caught
        check_stream(*graph.arm_states())
        assert graph.dead() == {}
    for log in tmp_path.glob("*.log"):
        text = log.read_text(errors="replace")
        assert not ERROR.search(text), f"{log.name}:\n{text[-3000:]}"
