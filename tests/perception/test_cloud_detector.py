"""Point-cloud detector: the empty-shell test on constructed clouds, organised ==
unorganised, sizes, empty input."""

import numpy as np
import pytest

from ballcatch.perception.camera import default_camera, depth_to_cloud
from ballcatch.perception.cloud import CloudDetector
from ballcatch.perception.scene import ray_sphere

CAM = default_camera()


def sphere_front(centre_world, radius, spacing=0.004):
    """Points (N, 3) m camera frame on the camera-facing surface of a sphere."""
    c = CAM.to_cam(np.asarray(centre_world, float))
    d = np.linalg.norm(c)
    ax = c / d
    e1 = np.cross(ax, [0, 1.0, 0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(ax, e1)
    g = np.arange(-radius, radius + 1e-9, spacing)
    a, b = np.meshgrid(g, g)
    a, b = a.ravel(), b.ravel()
    keep = a * a + b * b < radius * radius
    targets = c + a[keep, None] * e1 + b[keep, None] * e2  # the disc through the centre
    rays = targets / np.linalg.norm(targets, axis=1, keepdims=True)
    t = ray_sphere(np.zeros(3), rays, c, radius)
    return rays[np.isfinite(t)] * t[np.isfinite(t), None]


def plane_patch(centre_world, size=0.4, spacing=0.01, normal_axis=1):
    g = np.arange(-size / 2, size / 2, spacing)
    a, b = np.meshgrid(g, g)
    pts = np.zeros((a.size, 3))
    axes = [i for i in range(3) if i != normal_axis]
    pts[:, axes[0]] = a.ravel()
    pts[:, axes[1]] = b.ravel()
    return CAM.to_cam(pts + np.asarray(centre_world, float))


def test_isolated_ball_is_found_at_its_centre():
    centre = np.array([0.2, 2.0, 1.0])
    dets = CloudDetector().detect_cloud(sphere_front(centre, 0.035), CAM)
    assert len(dets) == 1
    np.testing.assert_allclose(dets[0].point_world(CAM), centre, atol=0.002)


def test_shell_must_be_empty():
    centre = np.array([0.2, 2.0, 1.0])
    ball = sphere_front(centre, 0.035)
    near = plane_patch(centre + [0, 0.09, 0])  # a wall 9 cm behind the centre: in the shell
    far = plane_patch(centre + [0, 0.40, 0])  # 40 cm behind: outside the shell
    det = CloudDetector()
    assert det.detect_cloud(np.vstack((ball, near)), CAM) == []
    found = det.detect_cloud(np.vstack((ball, far)), CAM)
    assert len(found) == 1
    np.testing.assert_allclose(found[0].point_world(CAM), centre, atol=0.002)


def test_bigger_or_smaller_clusters_are_not_the_ball():
    det = CloudDetector()
    assert det.detect_cloud(sphere_front([0.0, 2.0, 1.0], 0.12), CAM) == []  # too big for the core
    assert det.detect_cloud(sphere_front([0.0, 2.0, 1.0], 0.05), CAM) == []  # a hand: too wide
    few = sphere_front([0.0, 2.0, 1.0], 0.035)[:5]
    assert det.detect_cloud(few, CAM) == []  # below min_core_points


def test_outside_the_work_volume_is_ignored():
    det = CloudDetector()
    assert det.detect_cloud(sphere_front([0.0, 2.0, 0.05], 0.035), CAM) == []  # at the floor
    assert det.detect_cloud(sphere_front([0.0, 4.4, 1.0], 0.035), CAM) == []  # by the thrower


def test_organised_equals_unorganised_and_two_balls(kinect):
    f = kinect.render(np.array([[0.3, 2.0, 1.0], [-0.4, 2.6, 1.1]]), np.random.default_rng(4))
    cloud = depth_to_cloud(kinect.camera.intrinsics, f.depth_m)
    det = CloudDetector()
    a = det.detect_cloud(cloud, kinect.camera)
    flat = cloud.reshape(-1, 3)
    perm = np.random.default_rng(0).permutation(flat.shape[0])
    b = det.detect_cloud(flat[perm], kinect.camera)
    assert len(a) == 2 and len(b) == 2
    for x, y in zip(a, b, strict=True):
        np.testing.assert_allclose(x.point_cam, y.point_cam, atol=1e-6)
    truth = sorted(tuple(t.in_world) for t in f.balls)
    found = sorted(tuple(d.point_world(kinect.camera)) for d in a)
    np.testing.assert_allclose(found, truth, atol=0.01)


def test_empty_and_nan_clouds():
    det = CloudDetector()
    assert det.detect_cloud(np.zeros((0, 3)), CAM) == []
    assert det.detect_cloud(np.full((48, 64, 3), np.nan, np.float32), CAM) == []
    assert det.detect(None, np.zeros((480, 640), np.float32), CAM) == []


def test_validation():
    with pytest.raises(ValueError, match="lo < hi"):
        CloudDetector(volume_lo=(0, 0, 0), volume_hi=(1, -1, 1))
    with pytest.raises(ValueError, match="voxel"):
        CloudDetector(voxel=0.0)
    with pytest.raises(ValueError, match="needs a depth"):
        CloudDetector().detect(None, None, CAM)
