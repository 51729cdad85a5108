"""RViz with the shipped config under Xvfb: the arm, the ball, the trajectory and the catch point
are drawn (colours found in a screenshot of the 3-D view)."""

from __future__ import annotations

import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from ballcatch.ros.robot_description import ARM_RGBA, cyton_urdf

pytestmark = pytest.mark.ros

TIMEOUT = 90.0  # s: RViz on llvmpipe on a shared 2-core machine can be slow to start
BACKGROUND = np.array([48, 48, 48])  # the config's Background Color


def tail(log: Path, n: int = 3000) -> str:
    return log.read_text(errors="replace")[-n:] if log.exists() else "(no log)"


def render_area(rgb: np.ndarray) -> np.ndarray:
    """The part of the screenshot where the 3-D view is: the bounding box of the rows and
    columns mostly made of the background colour."""
    bg = np.all(np.abs(rgb.astype(int) - BACKGROUND) <= 3, axis=2)
    rows = np.flatnonzero(bg.mean(axis=1) > 0.3)
    cols = np.flatnonzero(bg.mean(axis=0) > 0.3)
    if rows.size == 0 or cols.size == 0:
        return rgb[:0, :0]
    return rgb[rows[0] : rows[-1] + 1, cols[0] : cols[-1] + 1]


def colour_masks(view: np.ndarray) -> dict[str, np.ndarray]:
    """Pixels of each object's colour, allowing for shading (ratios, not exact values)."""
    r, g, b = (view[..., i].astype(float) for i in range(3))
    # the arm: ARM_RGBA = (1, 0.45, 0) shaded -> red high, green about half of red, no blue
    ratio = ARM_RGBA[1] / ARM_RGBA[0]
    return {
        "arm": (r > 120) & (np.abs(g / np.maximum(r, 1) - ratio) < 0.2) & (b < 0.2 * r),
        "catch": (g > 120) & (r < 0.35 * g) & (b < 0.35 * g),  # pure green sphere
        "ball": (r > 200) & (g > 200) & (b > 200),  # white sphere
        "trajectory": (b > 120) & (r < 0.6 * b) & (g > 0.35 * b) & (g < 0.9 * b),  # light blue
    }


def test_rviz_draws_arm_ball_trajectory_and_catch_point(roscore, rosnode, tmp_path):
    import rospy
    from visualization_msgs.msg import Marker, MarkerArray

    from ballcatch.ros.messages import ball_marker, trajectory_markers
    from ballcatch.ros.processes import (
        VirtualDisplay,
        python_node,
        robot_state_publisher_cmd,
        rviz_cmd,
        rviz_config_path,
        set_param,
        start,
        stop,
    )
    from ballcatch.ros.topics import BALL_MARKER, PREDICTED_TRAJECTORY, ROBOT_DESCRIPTION

    set_param(roscore.master_uri, ROBOT_DESCRIPTION, cyton_urdf())
    ball_pub = rospy.Publisher(BALL_MARKER, Marker, queue_size=1, latch=True)
    traj_pub = rospy.Publisher(PREDICTED_TRAJECTORY, MarkerArray, queue_size=1, latch=True)
    # a throw from the +y side (SPEC §2) towards a catch point in front of the arm
    s = np.linspace(0.0, 1.0, 15)[:, None]
    start_p, catch_p = np.array([0.0, 2.5, 1.3]), np.array([0.0, 0.45, 0.55])
    path = start_p + s * (catch_p - start_p) + np.c_[0 * s, 0 * s, 0.6 * s * (1 - s)]
    procs = []
    shot = tmp_path / "rviz.png"
    found: dict[str, int] = {}
    errors: list[bytes] = []
    with VirtualDisplay(log=tmp_path / "xvfb.log") as display:
        try:
            logs = [tmp_path / "rsp.log", tmp_path / "hold_pose.log", tmp_path / "rviz.log"]
            procs.append(start(robot_state_publisher_cmd(), roscore.env, logs[0]))
            procs.append(start(python_node("ballcatch.ros.nodes.hold_pose", "--pose", "standard"),
                               roscore.env, logs[1]))
            procs.append(start(rviz_cmd(rviz_config_path()), display.env(roscore.env), logs[2]))
            deadline = time.monotonic() + TIMEOUT
            while time.monotonic() < deadline:
                stamp = rospy.Time.now()
                ball_pub.publish(ball_marker(path[6], radius=0.05, stamp=stamp))
                traj_pub.publish(trajectory_markers(path, catch_p, stamp=stamp))
                time.sleep(1.0)
                dead = [log for p, log in zip(procs, logs, strict=True) if p.poll() is not None]
                assert not dead, "\n".join(f"{log.name} exited:\n{tail(log)}" for log in dead)
                try:
                    rgb = np.asarray(Image.open(display.screenshot(shot)).convert("RGB"))
                except subprocess.CalledProcessError as e:  # X not ready yet: try again
                    errors.append(e.stderr)
                    continue
                view = render_area(rgb)
                found = {k: int(m.sum()) for k, m in colour_masks(view).items()}
                if view.size and min(found.values()) >= 20 and found["arm"] >= 300:
                    break
        finally:
            for p in reversed(procs):
                stop(p)
            ball_pub.unregister()
            traj_pub.unregister()
    assert shot.exists(), f"no screenshot; import said: {errors[-1:]}"
    rgb = np.asarray(Image.open(shot).convert("RGB"))
    view = render_area(rgb)
    # not blank: a 3-D view of sensible size, mostly background but with content
    assert view.shape[0] > 300 and view.shape[1] > 500, view.shape
    bg_share = np.all(np.abs(view.astype(int) - BACKGROUND) <= 3, axis=2).mean()
    assert 0.3 < bg_share < 0.99, bg_share
    assert len(np.unique(view.reshape(-1, 3), axis=0)) > 50
    # every object drawn, in its colour
    assert found["arm"] >= 300, found
    assert found["catch"] >= 20 and found["ball"] >= 20 and found["trajectory"] >= 20, found
    # placed where they were published: the ball (z = 1.13 m) is drawn above the catch
    # point (z = 0.55 m), and the catch point beside the arm's tip (both near y = 0.4 m)
    masks = colour_masks(view)
    rows = {k: np.nonzero(m)[0].mean() for k, m in masks.items()}
    assert rows["ball"] < rows["catch"], rows


def _bag_string(bag: Path, topic: str) -> str:
    """The last std_msgs/String on ``topic`` of a ROS 1 bag (rosbags, no ROS)."""
    from rosbags.rosbag1 import Reader
    from rosbags.typesys import Stores, get_typestore

    types = get_typestore(Stores.ROS1_NOETIC)
    with Reader(bag) as reader:
        conns = [c for c in reader.connections if c.topic == topic]
        assert conns, f"{bag} has no {topic}: {sorted({c.topic for c in reader.connections})}"
        data = [types.deserialize_ros1(raw, c.msgtype).data
                for c, _, raw in reader.messages(connections=conns)]
    return data[-1]


def _play_and_count(display, env, bag: Path, tmp_path: Path, topics: list[str] | None,
                    seconds: float, stop_at_arm: int | None) -> dict[str, int]:
    """Play ``bag`` (only ``topics`` if given) in a loop with /clock; screenshot every second
    for up to ``seconds`` (until ``stop_at_arm`` arm pixels); the last colour counts."""
    from ballcatch.ros.processes import ros_tool, start, stop

    log = tmp_path / "play.log"
    cmd = [ros_tool("rosbag", "python3-rosbag"), "play", "--clock", "--loop", "-q", str(bag)]
    play = start(cmd + (["--topics", *topics] if topics else []), env, log)
    found: dict[str, int] = {}
    try:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            time.sleep(1.0)
            assert play.poll() is None, tail(log)
            try:
                rgb = np.asarray(Image.open(display.screenshot(tmp_path / "rviz.png"))
                                 .convert("RGB"))
            except subprocess.CalledProcessError:
                continue
            view = render_area(rgb)
            found = {k: int(m.sum()) for k, m in colour_masks(view).items()}
            found["view_rows"], found["view_cols"] = view.shape[:2]
            if stop_at_arm is not None and view.size and found["arm"] >= stop_at_arm:
                break
    finally:
        stop(play)
    return found


def test_a_recorded_bag_played_into_rviz_shows_the_arm(roscore, tmp_path):
    """`ballcatch record` -> `rosbag play --clock` into RViz with nothing else running (no
    robot_state_publisher, no arm node): the URDF comes from the bag's /robot_description
    and the transforms from its /tf and /tf_static, and the Cyton is drawn. Control: the
    same bag without /tf_static leaves the arm undrawn (world -> base_link is missing)."""
    import os
    import sys

    from ballcatch.ros.processes import VirtualDisplay, rviz_cmd, rviz_config_path, set_param
    from ballcatch.ros.processes import start as start_process
    from ballcatch.ros.processes import stop as stop_process
    from ballcatch.ros.topics import ROBOT_DESCRIPTION

    bag = tmp_path / "run.bag"
    r = subprocess.run([sys.executable, "-m", "ballcatch", "record", str(bag), "--landing",
                        "0.1", "-0.1"], capture_output=True, text=True, env=dict(os.environ),
                       timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    urdf = _bag_string(bag, ROBOT_DESCRIPTION)
    assert urdf == cyton_urdf()
    set_param(roscore.master_uri, ROBOT_DESCRIPTION, urdf)  # RViz reads the parameter
    set_param(roscore.master_uri, "/use_sim_time", True)  # the bag's /clock drives RViz
    try:
        with VirtualDisplay(log=tmp_path / "xvfb.log") as display:
            rviz = start_process(rviz_cmd(rviz_config_path()), display.env(roscore.env),
                                 tmp_path / "rviz.log")
            try:
                time.sleep(3.0)
                without = _play_and_count(display, roscore.env, bag, tmp_path,
                                          ["/tf", "/joint_states", "/ball3D"], 12.0, None)
                full = _play_and_count(display, roscore.env, bag, tmp_path, None, TIMEOUT, 300)
                assert rviz.poll() is None, tail(tmp_path / "rviz.log")
            finally:
                stop_process(rviz)
    finally:
        set_param(roscore.master_uri, "/use_sim_time", False)
    assert without.get("view_rows", 0) > 300, without  # RViz was drawing
    assert without["arm"] < 30, without
    assert full["arm"] >= 300, (full, tail(tmp_path / "rviz.log"))
    assert full["view_rows"] > 300 and full["view_cols"] > 500, full


def test_graph_restarts_an_rviz_that_died_on_its_own_once(roscore, rosnode, tmp_path,
                                                           monkeypatch):
    """RViz under Xvfb has segfaulted at startup (exit -11) about once in 30 graph starts: a
    graph waiting for its nodes restarts the viewer once, and reports a second death."""
    import os
    import signal

    from ballcatch.ros.processes import VirtualDisplay
    from ballcatch.ros.runner import GraphConfig, GraphError, LiveGraph

    with VirtualDisplay(log=tmp_path / "xvfb.log") as display:
        monkeypatch.setenv("DISPLAY", display.display)
        monkeypatch.setenv("LIBGL_ALWAYS_SOFTWARE", "1")
        work = tmp_path / "graph"
        with LiveGraph(GraphConfig(rviz=True), work) as graph:
            first = graph.extra["rviz"]
            os.kill(first.pid, signal.SIGSEGV)  # what the crash looks like to the parent
            assert first.wait(timeout=30) == -signal.SIGSEGV
            graph.wait_ready()
            second = graph.extra["rviz"]
            assert second.pid != first.pid and second.poll() is None
            assert (work / "rviz.1.log").exists()
            os.kill(second.pid, signal.SIGSEGV)
            second.wait(timeout=30)
            with pytest.raises(GraphError, match="rviz"):
                graph.wait_ready(timeout=20)
            assert graph.dead() == {"rviz": -signal.SIGSEGV}
