"""Synthetic Kinect: geometry against closed forms, the noise model's statistics,
holes, determinism, ground truth, files on disk."""

import math
from dataclasses import replace

import numpy as np
import pytest

from ballcatch.perception.camera import KINECT_V1, Camera, default_cam2world
from ballcatch.perception.color import ColorDetector
from ballcatch.perception.frames_io import read_bgr, read_depth, write_frame, write_sequence
from ballcatch.perception.kinect_noise import IDEAL_DEPTH, KinectDepthModel
from ballcatch.perception.scene import WALL, Plane, Scene
from ballcatch.perception.synthetic import BALL_RADIUS, LightingModel, SyntheticKinect

QUIET = LightingModel(rgb_noise=0.0, flicker_amplitude=0.0)


def wall_camera(distance: float, depth_model: KinectDepthModel) -> SyntheticKinect:
    """A level camera facing a wall ``distance`` m away (fronto-parallel: z = distance)."""
    cam = Camera(KINECT_V1.scaled(0.5), default_cam2world(position=(0, 0, 1.0), pitch=0.0))
    scene = Scene((Plane((0, distance, 0), (0, -1, 0), WALL, name="wall"),))
    return SyntheticKinect(cam, scene, depth_model=depth_model, lighting=QUIET)


def test_same_seed_same_frame_different_seed_differs(kinect):
    p = np.array([0.1, 2.0, 1.0])
    a = kinect.render(p, np.random.default_rng(5), time=0.1)
    b = kinect.render(p, np.random.default_rng(5), time=0.1)
    c = kinect.render(p, np.random.default_rng(6), time=0.1)
    assert np.array_equal(a.bgr, b.bgr) and np.array_equal(a.depth_m, b.depth_m)
    assert not np.array_equal(a.depth_m, c.depth_m)


def test_truth_is_the_projection_of_the_centre(kinect):
    p = np.array([-0.3, 2.5, 0.8])
    f = kinect.render(p, np.random.default_rng(0))
    c = kinect.camera.to_cam(p)
    t = f.truth
    np.testing.assert_allclose(t.in_cam, c)
    np.testing.assert_allclose(t.pixel, [525 * c[0] / c[2] + 319.5, 525 * c[1] / c[2] + 239.5])
    assert t.radius_px == pytest.approx(525 * BALL_RADIUS / math.sqrt(c @ c - BALL_RADIUS ** 2))
    assert t.in_view and t.in_range and t.visible_fraction == 1.0 and t.detectable


def test_ideal_depth_at_the_centre_pixel_is_the_front_of_the_sphere(kinect_ideal):
    p = np.array([0.2, 1.8, 0.9])
    f = kinect_ideal.render(p, np.random.default_rng(0))
    c = f.truth.in_cam
    # the ray through the centre meets the sphere at range |c| - R
    u, v = np.rint(f.truth.pixel).astype(int)
    ray = np.array([(u - 319.5) / 525, (v - 239.5) / 525, 1.0])
    ray_unit = ray / np.linalg.norm(ray)
    b = ray_unit @ c
    rng_front = b - math.sqrt(b * b - (c @ c - BALL_RADIUS ** 2))
    assert f.depth_m[v, u] == pytest.approx(rng_front * ray_unit[2], abs=0.0006)  # whole mm


def test_depth_noise_grows_with_z_squared():
    model = KinectDepthModel(quantise=False, edge_dropout=0.0, dropout=0.0)
    for z in (1.5, 3.0, 4.0):
        k = wall_camera(z, model)
        f = k.render(np.array([0.0, -5.0, 1.0]), np.random.default_rng(1))  # ball behind camera
        d = f.depth_m[f.depth_m > 0]
        assert d.size > 0.99 * f.depth_m.size
        assert np.mean(d) == pytest.approx(z, abs=2e-4)
        assert np.std(d) == pytest.approx(1.6e-3 * z * z, rel=0.03)


def test_depth_is_quantised_in_disparity_steps():
    model = KinectDepthModel(k=0.0, edge_dropout=0.0, dropout=0.0)
    f = wall_camera(3.0, model).render(np.array([0, -5.0, 1.0]), np.random.default_rng(1))
    values = np.unique(f.depth_m[f.depth_m > 0])
    fb = 8 * 580 * 0.075
    assert values.size == 1
    assert values[0] == pytest.approx(round(fb / round(fb / 3.0) * 1000) / 1000, abs=1e-6)
    assert model.step(3.0) == pytest.approx(9 / fb)  # 2.6 cm at 3 m


@pytest.mark.parametrize("z", [0.6, 5.0])
def test_out_of_range_has_no_depth(z):
    f = wall_camera(z, IDEAL_DEPTH).render(np.array([0, -5.0, 1.0]), np.random.default_rng(1))
    assert np.count_nonzero(f.depth_m) == 0


def test_projector_shadow_next_to_the_ball():
    """Holes appear beside a ball in front of a wall only when the projector is offset."""
    counts = []
    for offset in ((0.05, 0.0, 0.0), (0.0, 0.0, 0.0)):
        k = wall_camera(2.5, replace(IDEAL_DEPTH, projector_offset=offset))
        f = k.render(np.array([0.0, 1.2, 1.0]), np.random.default_rng(1))
        counts.append(np.count_nonzero(f.depth_m == 0))
    assert counts[0] > 20 and counts[1] == 0


def test_ball_hidden_by_the_thrower(kinect):
    f = kinect.render(np.array([0.0, 4.5, 1.2]), np.random.default_rng(0))  # behind the torso
    assert f.truth.visible_fraction == 0.0 and not f.truth.detectable


def test_motion_blur_stretches_the_blob_along_the_motion():
    k = SyntheticKinect(lighting=QUIET, exposure=0.02)
    f = k.render(np.array([0.0, 1.5, 0.9]), np.random.default_rng(0),
                 velocities=np.array([[4.0, 0.0, 0.0]]))  # moving along image +u
    blob = ColorDetector().blobs(f.bgr)[0]
    a, b = blob.axes
    assert a > 1.4 * b
    assert abs(math.sin(blob.orientation)) < 0.1  # major axis horizontal


def test_two_balls_have_two_truths(kinect):
    f = kinect.render(np.array([[0.3, 2.0, 1.0], [-0.3, 2.0, 1.0]]), np.random.default_rng(0))
    assert len(f.balls) == 2 and all(b.detectable for b in f.balls)
    assert f.balls[0].pixel[0] > f.balls[1].pixel[0]


def test_png_round_trip_is_exact_in_mm(kinect, tmp_path):
    f = kinect.render(np.array([0.1, 2.0, 1.0]), np.random.default_rng(2))
    rgb_path, depth_path = write_frame(tmp_path, 0, f)
    assert np.array_equal(read_bgr(rgb_path), f.bgr)
    d = read_depth(depth_path)
    assert np.array_equal(np.rint(d * 1000), np.rint(f.depth_m * 1000))
    assert f.depth_mm().dtype == np.uint16 and f.depth_mm().max() <= 4500


def test_sequence_writes_truth_without_nan(kinect, tmp_path):
    import json

    P = np.array([[0.0, 4.0, 0.0], [0.0, 3.0, 1.0]])
    n = write_sequence(tmp_path, kinect.render_sequence(P, np.array([0.0, 0.2]),
                                                        np.random.default_rng(0)))
    truth = json.loads((tmp_path / "truth.json").read_text())
    assert n == 2 and len(truth) == 2
    assert truth[0]["balls"][0]["in_range"] is False  # 4.7 m away: beyond 4.5 m
    assert truth[1]["balls"][0]["detectable"] is True


def test_bad_arguments(kinect):
    with pytest.raises(ValueError, match="shape"):
        kinect.render(np.zeros(2), np.random.default_rng(0))
    with pytest.raises(ValueError, match="colour"):
        SyntheticKinect(ball_colour="green")
    with pytest.raises(ValueError, match="z_min < z_max"):
        KinectDepthModel(z_min=5.0, z_max=4.0)
