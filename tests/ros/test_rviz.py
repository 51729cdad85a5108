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
