"""Fusion: depth consistency removes same-coloured non-balls and recovers a ball seen
against a same-coloured object."""

import numpy as np
import pytest

from ballcatch.perception.color import ColorDetector
from ballcatch.perception.fused import FusedDetector
from ballcatch.perception.scene import BALL_COLOURS, SHIRT, Box, Sphere, default_scene
from ballcatch.perception.synthetic import LightingModel, SyntheticKinect


@pytest.fixture(scope="module")
def table_scene():
    """A grey table top at z = 0.8 m around (0, 2, .) and a static blue ball twice the size."""
    scene = default_scene().with_objects(
        Box((-0.3, 1.8, 0.0), (0.3, 2.2, 0.8), SHIRT, "table"),
        Sphere((0.6, 2.6, 0.9), 0.07, BALL_COLOURS["blue"], "big blue ball"),
    )
    return SyntheticKinect(scene=scene, lighting=LightingModel(gain_range=(1.0, 1.0)))


def test_ball_resting_on_a_table_is_not_flying(table_scene):
    fused, colour = FusedDetector(), ColorDetector()
    cam = table_scene.camera
    resting = table_scene.render(np.array([0.0, 2.0, 0.8 + 0.035]), np.random.default_rng(0))
    near = [d for d in colour.detect(resting.bgr, resting.depth_m, cam)
            if np.hypot(*(np.array(d.pixel) - resting.truth.pixel)) < 3]
    assert len(near) == 1  # colour sees it
    assert all(np.linalg.norm(d.point_cam - resting.truth.in_cam) > 0.05
               for d in fused.detect(resting.bgr, resting.depth_m, cam))
    flying = table_scene.render(np.array([0.0, 2.0, 1.2]), np.random.default_rng(0))
    dets = fused.detect(flying.bgr, flying.depth_m, cam)
    assert len(dets) == 1
    assert np.linalg.norm(dets[0].point_cam - flying.truth.in_cam) < 0.01


def test_size_check_rejects_the_big_ball_colour_prefers_it(table_scene):
    f = table_scene.render(np.array([0.0, 1.5, 1.3]), np.random.default_rng(1))
    cam = table_scene.camera
    colour = ColorDetector().detect(f.bgr, f.depth_m, cam)
    fused = FusedDetector().detect(f.bgr, f.depth_m, cam)
    assert len(colour) == 2
    assert np.linalg.norm(colour[0].point_cam - f.truth.in_cam) > 0.5  # largest blob: wrong
    assert len(fused) == 1 and np.linalg.norm(fused[0].point_cam - f.truth.in_cam) < 0.01
    big = FusedDetector().check(ColorDetector().blobs(f.bgr)[0], colour[0], f.depth_m, cam)
    assert big[0] is False and big[2].startswith("size")


def test_ball_in_front_of_a_same_coloured_ball_is_split_out(table_scene):
    cam = table_scene.camera
    big = np.array([0.6, 2.6, 0.9])
    # on the line of sight to the big ball, 1 m closer, offset by 6 cm
    p = cam.position + (big - cam.position) * 0.55 + np.array([0.0, 0.0, 0.03])
    f = table_scene.render(p, np.random.default_rng(2))
    colour = ColorDetector().detect(f.bgr, f.depth_m, cam)
    assert len(colour) == 1  # merged with the big ball in the colour mask
    fused = FusedDetector().detect(f.bgr, f.depth_m, cam)
    assert len(fused) == 1
    assert np.linalg.norm(fused[0].point_cam - f.truth.in_cam) < 0.015
