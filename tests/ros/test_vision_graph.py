"""Camera in the loop on the live graph: synthetic Kinect frames (sensor_msgs/Image +
organised PointCloud2) -> vision node (time-synchronised, fused detector) -> /ballCord -> ...

Reference: the simulator with the same camera in the loop (the same renderer, frame
generator and detector as the ball_source and vision nodes), so the two see identical
measurements. They agree while every frame has a detection; from the first frame
without one the simulator still runs the strategy on the old prediction, while the
graph gets no message (the arm holds after its command timeout).
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from ballcatch.robot import CYTON_3DOF, STANDARD_POSE
from ballcatch.ros.runner import GraphConfig, LiveGraph
from ballcatch.sim import SimConfig, TrialBatch, record, simulate_batch
from ballcatch.throws import position, throw_to

pytestmark = pytest.mark.ros


def camera_reference(th, seed: int):
    from ballcatch.perception.camera import KINECT_V1, Camera, default_cam2world
    from ballcatch.perception.camera_loop import locate_ball
    from ballcatch.perception.detectors import make_detector
    from ballcatch.perception.synthetic import SyntheticKinect

    cam = Camera(KINECT_V1, default_cam2world())
    renderer, detector = SyntheticKinect(cam), make_detector("fused")

    def measurements(k, t, truth):  # as ball_source renders frame k and vision detects
        frame = renderer.render(truth[0], np.random.default_rng([seed, k]), time=k / 30.0)
        p, _ = locate_ball(frame.bgr, frame.depth_m, cam, detector)
        return (np.zeros((1, 3)) if p is None else p[None]), np.array([p is not None])

    batch = TrialBatch(p0=th.p0, v=th.v, q0=STANDARD_POSE, max_speed=CYTON_3DOF.max_speed,
                       noise=0.0, seed=np.array([seed]))
    return record(simulate_batch(SimConfig(), batch, log=True, measurements=measurements), 0, seed)


def test_camera_graph_sees_and_catches_like_the_simulator(roscore, rosnode, tmp_path):
    import rospy
    from geometry_msgs.msg import PointStamped

    th = throw_to((0.1, -0.1))
    rec = camera_reference(th, seed=0)
    assert rec.caught
    points = []
    with LiveGraph(GraphConfig(source="camera"), tmp_path) as graph:
        sub = rospy.Subscriber("/ballCord", PointStamped, lambda m: points.append(
            (m.header.stamp.secs * 10**9 + m.header.stamp.nsecs, m.point.x, m.point.y,
             m.point.z)), queue_size=100)
        deadline = time.monotonic() + 20
        while sub.get_num_connections() == 0 and time.monotonic() < deadline:
            time.sleep(0.05)
        out = graph.throw(th.p0[0], th.v[0], q0=STANDARD_POSE, seed=0)
        sub.unregister()
        assert "vision" in graph.latency_summary()
    assert out.result["caught"] is True
    valid = rec.logs["valid"]
    assert len(points) == int(valid.sum()) >= 20
    p = np.array([row[1:] for row in points])
    t = (np.array([row[0] for row in points]) - out.truth["t_release_ns"]) * 1e-9
    np.testing.assert_allclose(t, rec.logs["t"][valid], atol=1e-9)
    np.testing.assert_allclose(p, rec.logs["measured"][valid], atol=1e-12)  # same detections
    err = np.linalg.norm(p - position(th.p0[0], th.v[0], t), axis=1)
    assert np.median(err) < 0.01
    # identical joints up to the first frame without a detection after detections began
    first = int(np.argmax(valid))
    gaps = np.flatnonzero(~valid[first:])
    upto = first + (int(gaps[0]) if gaps.size else valid.size - first)
    diff = np.abs(out.q_at(rec.logs["t"][:upto]) - rec.logs["q"][:upto]).max()
    assert diff < 1e-6
