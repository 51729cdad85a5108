"""Acceptance numbers on seeded synthetic throws of the study's landing grid (30 Hz,
Kinect noise model, lighting changes): detection rate, 3-D error, false detections
with same-coloured distractors (fused vs colour alone)."""

import numpy as np
import pytest

from ballcatch.perception.detectors import make_detector
from ballcatch.perception.evaluate import score

STEP = 21  # 15 of the 315 throws, 31 frames each


def frames_of(kinect, seed, grid_throws):
    rng = np.random.default_rng(seed)
    out = []
    for positions, times in grid_throws(STEP):
        out.extend(kinect.render_sequence(positions, times, rng))
    return out


@pytest.fixture(scope="module")
def plain_frames(kinect, grid_throws):
    return frames_of(kinect, 11, grid_throws)


@pytest.fixture(scope="module")
def distractor_frames(kinect_distractors, grid_throws):
    return frames_of(kinect_distractors, 12, grid_throws)


@pytest.mark.parametrize("name", ["color", "cloud", "fused"])
def test_detection_rate_and_error(plain_frames, kinect, name):
    s = score(plain_frames, make_detector(name), kinect.camera)
    print(f"{name}: {s.summary()}")
    assert s.detectable > 300  # the camera sees most of each flight
    assert s.detection_rate >= 0.99, s.summary()
    assert s.median_error(3.5) <= 0.015, s.summary()
    assert s.false_rate <= 0.01, s.summary()


def test_distractors_fool_colour_not_fusion(distractor_frames, kinect_distractors):
    cam = kinect_distractors.camera
    colour = score(distractor_frames, make_detector("color"), cam)
    fused = score(distractor_frames, make_detector("fused"), cam)
    print(f"false detections with blue distractors: colour {colour.false_rate:.3f}, "
          f"fused {fused.false_rate:.3f} of {fused.frames} frames")
    assert fused.false_rate <= 0.01
    assert colour.false_rate > 0.5  # the bigger blue ball on the floor wins "largest blob"
    assert fused.detection_rate >= 0.99
    assert fused.median_error(3.5) <= 0.015
