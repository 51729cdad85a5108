"""Pinhole model, clouds and extrinsics: round trips, closed forms, batch == loop."""

import math

import numpy as np
import pytest

from ballcatch.perception.camera import (
    KINECT_V1,
    Camera,
    CameraIntrinsics,
    check_rigid,
    cloud_to_depth,
    default_cam2world,
    deproject,
    depth_to_cloud,
    invert_transform,
    look_at,
    parse_intrinsics,
    project,
    transform_points,
)


def test_kinect_defaults():
    assert (KINECT_V1.fx, KINECT_V1.fy, KINECT_V1.cx, KINECT_V1.cy) == (525, 525, 319.5, 239.5)
    assert KINECT_V1.shape == (480, 640)
    h, v = KINECT_V1.fov_deg
    assert h == pytest.approx(math.degrees(2 * math.atan(320 / 525)))
    assert v == pytest.approx(math.degrees(2 * math.atan(240 / 525)))


def test_project_closed_form_and_principal_point():
    px, z = project(KINECT_V1, np.array([[0.0, 0.0, 2.0], [0.5, -0.25, 2.0]]))
    np.testing.assert_allclose(px[0], [319.5, 239.5])
    np.testing.assert_allclose(px[1], [319.5 + 525 * 0.25, 239.5 - 525 * 0.125])
    np.testing.assert_allclose(z, [2.0, 2.0])


def test_project_deproject_round_trip_batched():
    rng = np.random.default_rng(0)
    intr = CameraIntrinsics(320, 240, 300.0, 310.0, 161.0, 118.5)
    pts = np.column_stack((rng.uniform(-1, 1, (4, 5, 2)).reshape(-1, 2),
                           rng.uniform(0.5, 5, 20))).reshape(4, 5, 3)
    px, z = project(intr, pts)
    assert px.shape == (4, 5, 2)
    np.testing.assert_allclose(deproject(intr, px, z), pts, atol=1e-12)
    # batch == loop
    for i in range(4):
        for j in range(5):
            p1, _ = project(intr, pts[i, j])
            np.testing.assert_allclose(p1, px[i, j])


def test_depth_to_cloud_matches_deproject_and_marks_holes():
    rng = np.random.default_rng(1)
    intr = CameraIntrinsics(64, 48, 50.0, 52.0, 31.5, 23.5)
    depth = rng.uniform(0.8, 4.0, (48, 64)).astype(np.float32)
    depth[3, 5] = 0.0
    depth[7, 9] = np.nan
    cloud = depth_to_cloud(intr, depth)
    assert cloud.shape == (48, 64, 3)
    assert np.all(np.isnan(cloud[3, 5])) and np.all(np.isnan(cloud[7, 9]))
    v, u = 20, 40
    np.testing.assert_allclose(cloud[v, u], deproject(intr, np.array([u, v]), depth[v, u]),
                               rtol=1e-6)
    # re-projecting the cloud gives the depth image back
    back = cloud_to_depth(intr, cloud.reshape(-1, 3))
    ok = depth > 0
    np.testing.assert_allclose(back[ok], depth[ok], rtol=1e-6)
    assert back[3, 5] == 0 and back[7, 9] == 0


def test_depth_to_cloud_rejects_wrong_size():
    with pytest.raises(ValueError, match="does not match"):
        depth_to_cloud(KINECT_V1, np.zeros((10, 10)))


def test_look_at_optical_frame_convention():
    T = look_at([0, 0, 1], [0, 5, 1])  # looking along +y, z up
    check_rigid(T)
    np.testing.assert_allclose(T[:3, 2], [0, 1, 0], atol=1e-12)  # optical z forward
    np.testing.assert_allclose(T[:3, 0], [1, 0, 0], atol=1e-12)  # image x right = world +x
    np.testing.assert_allclose(T[:3, 1], [0, 0, -1], atol=1e-12)  # image y down


def test_default_pose_sees_thrower_and_flight():
    cam = Camera(KINECT_V1, default_cam2world())
    assert cam.position[1] < 0 and cam.position[2] > 0.5  # behind and above the robot
    # optical axis: along +y, 10 deg down
    z_axis = cam.cam2world[:3, 2]
    assert z_axis[1] > 0.98 and z_axis[2] == pytest.approx(-math.sin(math.radians(10)))
    for p in ([0, 4.35, 1.6], [0, 2.0, 1.2], [0.5, 1.0, 0.7]):  # head, apex, near the robot
        px, z = cam.project_world(np.array(p))
        assert z > 0 and 0 <= px[0] < 640 and 0 <= px[1] < 480, p


def test_transforms_invert_and_compose():
    rng = np.random.default_rng(2)
    T = default_cam2world(position=(0.3, -0.5, 1.2), pitch=0.3, yaw=0.2)
    Ti = invert_transform(T)
    np.testing.assert_allclose(T @ Ti, np.eye(4), atol=1e-12)
    p = rng.normal(size=(7, 3))
    np.testing.assert_allclose(transform_points(Ti, transform_points(T, p)), p, atol=1e-12)
    cam = Camera(KINECT_V1, T)
    np.testing.assert_allclose(cam.to_cam(cam.to_world(p)), p, atol=1e-12)


def test_validation_messages():
    with pytest.raises(ValueError, match="fx"):
        CameraIntrinsics(fx=0.0)
    with pytest.raises(ValueError, match="width"):
        CameraIntrinsics(width=0)
    with pytest.raises(ValueError, match="4 numbers"):
        parse_intrinsics([1, 2, 3])
    bad = np.eye(4)
    bad[0, 0] = 2
    with pytest.raises(ValueError, match="orthonormal"):
        Camera(KINECT_V1, bad)


def test_scaled_intrinsics_keep_rays():
    half = KINECT_V1.scaled(0.5)
    assert half.shape == (240, 320)
    # the same 3-D point lands on the corresponding pixel
    p = np.array([0.3, -0.2, 2.0])
    full_px, _ = project(KINECT_V1, p)
    half_px, _ = project(half, p)
    np.testing.assert_allclose((half_px + 0.5) * 2 - 0.5, full_px)
