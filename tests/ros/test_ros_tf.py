"""roscore + robot_state_publisher + the URDF: tf base_link -> end_effector equals the 3-DOF FK."""

from __future__ import annotations

import time

import numpy as np
import pytest

from ballcatch.robot import CYTON_3DOF, forward, manipulability_pose
from ballcatch.ros.robot_description import cyton_urdf, joint_names

pytestmark = pytest.mark.ros

TIMEOUT = 30.0  # s, for processes to start and connect on a loaded 2-core machine


@pytest.fixture(scope="module")
def state_publisher(roscore, rosnode, tmp_path_factory):
    """Debian's robot_state_publisher on our URDF, and a tf2 buffer fed by it."""
    import tf2_ros

    from ballcatch.ros.processes import robot_state_publisher_cmd, set_param, start, stop
    from ballcatch.ros.topics import ROBOT_DESCRIPTION

    set_param(roscore.master_uri, ROBOT_DESCRIPTION, cyton_urdf())
    log = tmp_path_factory.mktemp("rsp") / "robot_state_publisher.log"
    proc = start(robot_state_publisher_cmd(), roscore.env, log)
    buffer = tf2_ros.Buffer()
    listener = tf2_ros.TransformListener(buffer)
    try:
        yield buffer
    finally:
        listener.unregister()
        stop(proc)


def wait_for(predicate, what: str, timeout: float = TIMEOUT):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value is not None and value is not False:
            return value
        time.sleep(0.05)
    pytest.fail(f"timed out after {timeout} s waiting for {what}")


def translation(tf) -> np.ndarray:
    t = tf.transform.translation
    return np.array([t.x, t.y, t.z])


def test_tf_matches_forward_kinematics(state_publisher, rosnode):
    import rospy
    import tf2_ros
    from sensor_msgs.msg import JointState

    from ballcatch.ros.messages import joint_state

    buffer = state_publisher
    pub = rospy.Publisher("/joint_states", JointState, queue_size=10)
    try:
        wait_for(lambda: pub.get_num_connections() > 0, "robot_state_publisher to subscribe")
        rng = np.random.default_rng(1234)
        qs = np.concatenate((rng.uniform(CYTON_3DOF.q_min, CYTON_3DOF.q_max, size=(12, 3)),
                             [[0.0, 0.0, 0.0], manipulability_pose(CYTON_3DOF)]))
        got = []
        for q in qs:
            def lookup(q=q):
                stamp = rospy.Time.now()
                pub.publish(joint_state(q, stamp=stamp))
                try:
                    return buffer.lookup_transform("base_link", "end_effector", stamp,
                                                   rospy.Duration(0.3))
                except (tf2_ros.LookupException, tf2_ros.ExtrapolationException,
                        tf2_ros.ConnectivityException):
                    return None
            got.append(translation(wait_for(lookup, f"tf at q = {q}")))
        np.testing.assert_allclose(np.array(got), forward(CYTON_3DOF, qs), rtol=0, atol=1e-6)
        # the world frame of SPEC §2 is the base frame (a static identity transform)
        world = buffer.lookup_transform("world", "base_link", rospy.Time(0), rospy.Duration(5.0))
        np.testing.assert_array_equal(translation(world), [0.0, 0.0, 0.0])
        assert world.transform.rotation.w == 1.0
    finally:
        pub.unregister()


def test_hold_pose_node_drives_tf_with_held_joints_at_zero(state_publisher, rosnode, roscore,
                                                           tmp_path):
    import rospy
    from sensor_msgs.msg import JointState

    from ballcatch.ros.processes import python_node, start, stop

    buffer = state_publisher
    received: list = []
    sub = rospy.Subscriber("/joint_states", JointState, received.append, queue_size=50)
    proc = start(python_node("ballcatch.ros.nodes.hold_pose", "--pose", "manipulability"),
                 roscore.env, tmp_path / "hold_pose.log")
    expected = forward(CYTON_3DOF, manipulability_pose(CYTON_3DOF))
    try:
        def at_pose():
            try:
                tf = buffer.lookup_transform("base_link", "end_effector", rospy.Time(0))
            except Exception:
                return None
            p = translation(tf)
            return p if np.abs(p - expected).max() < 1e-6 else None
        p = wait_for(at_pose, "the hold_pose node's pose on tf")
        np.testing.assert_allclose(p, expected, rtol=0, atol=1e-6)
        msg = wait_for(lambda: received[-1] if received else None, "a JointState")
        assert tuple(msg.name) == joint_names()
        np.testing.assert_array_equal(np.array(msg.position)[[2, 4, 5, 6]], 0.0)
        np.testing.assert_allclose(np.array(msg.position)[[0, 1, 3]],
                                   manipulability_pose(CYTON_3DOF), atol=0)
    finally:
        sub.unregister()
        stop(proc)
    assert proc.returncode in (0, -2), (tmp_path / "hold_pose.log").read_text()


def test_hold_pose_rejects_a_pose_outside_the_limits(roscore):
    import subprocess

    from ballcatch.ros.processes import python_node

    out = subprocess.run(python_node("ballcatch.ros.nodes.hold_pose", "--q", "0", "3", "0"),
                         env=roscore.env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    assert out.stderr.count("\n") == 1 and "outside the joint limits" in out.stderr
