"""The roslaunch files: the predictive and the prospective graphs, started by roslaunch, catch
the throws the in-process simulator catches, with the same joint trajectories (1e-6 rad)."""

from __future__ import annotations

import numpy as np
import pytest

from ballcatch.robot import STANDARD_POSE
from ballcatch.ros.runner import GraphConfig, LiveGraph
from ballcatch.sim import SimConfig, simulate_trial
from ballcatch.throws import throw_to

pytestmark = pytest.mark.ros


@pytest.mark.parametrize("strategy,landing", [("closest-point", (0.1, -0.1)),
                                              ("prospective", (0.0, -0.5))])
def test_launch_file_graph_matches_the_simulator(roscore, rosnode, tmp_path, strategy, landing):
    th = throw_to(landing)
    rec = simulate_trial(SimConfig(strategy=strategy), th.p0[0], th.v[0], q0=STANDARD_POSE)
    assert rec.caught
    with LiveGraph(GraphConfig(strategy=strategy), tmp_path, launch=True) as graph:
        out = graph.throw(th.p0[0], th.v[0], q0=STANDARD_POSE)
        assert "roslaunch" in graph.extra and not graph.procs  # nodes came from the launch file
    assert out.result["caught"] is True
    assert np.abs(out.q_at(rec.logs["t"]) - rec.logs["q"]).max() < 1e-6
    assert abs(out.result["min_distance"] - rec.min_distance) < 1e-6
    log = (tmp_path / "roslaunch.log").read_text()
    for node in ("estimation", "ik", "planning", "catch_monitor", "ball_source",
                 "robot_state_publisher"):
        assert f"process[{node}-" in log
