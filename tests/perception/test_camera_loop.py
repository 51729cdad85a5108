"""Camera in the loop: render -> detect -> world point."""

import numpy as np

from ballcatch.perception.camera_loop import CameraInTheLoop, locate_ball
from ballcatch.perception.detectors import make_detector


def test_observe_returns_the_world_point(kinect):
    loop = CameraInTheLoop(kinect, make_detector("fused"))
    p = np.array([0.25, 1.9, 1.0])
    obs = loop.observe(p, np.random.default_rng(0), velocity=np.array([0.0, -4.0, 1.0]))
    assert obs.point_world is not None
    assert np.linalg.norm(obs.point_world - p) < 0.01
    assert obs.detection.detector == "fused"
    # the ball hidden behind the thrower: no measurement
    hidden = loop.observe(np.array([0.0, 4.5, 1.2]), np.random.default_rng(0))
    assert hidden.point_world is None and hidden.detection is None


def test_observe_many_marks_missing_frames_without_nan(kinect, grid_throws):
    loop = CameraInTheLoop(kinect, make_detector("color"))
    positions, times = grid_throws(100)[1]
    points, valid = loop.observe_many(positions, times, np.random.default_rng(1))
    assert points.shape == positions.shape and np.all(np.isfinite(points))
    assert 15 <= valid.sum() < len(times)  # the release (4.7 m away) and landing are unseen
    assert np.all(points[~valid] == 0)
    err = np.linalg.norm(points[valid] - positions[valid], axis=1)
    assert np.median(err) < 0.01


def test_locate_ball_without_depth_gives_none(kinect):
    f = kinect.render(np.array([0.0, 2.0, 1.0]), np.random.default_rng(0))
    point, det = locate_ball(f.bgr, None, kinect.camera, make_detector("color"))
    assert point is None and det is None
