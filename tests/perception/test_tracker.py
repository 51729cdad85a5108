"""The tracker and its parts: circle fit under occlusion and at the image edge, streak
centre, range from apparent size, the candidate score, and detection rate vs exposure
on synthetic throws (motion blur rendered by the synthetic Kinect's ``exposure``)."""

import math

import cv2
import numpy as np
import pytest

from ballcatch.perception.ball_geometry import (
    ball_shape,
    fit_circle,
    point_from_pixel,
    range_from_radius,
)
from ballcatch.perception.blur_study import blur_study, grid_throws
from ballcatch.perception.camera import Camera, CameraIntrinsics, default_cam2world
from ballcatch.perception.color import find_blobs
from ballcatch.perception.scoring import ScoreParams
from ballcatch.perception.tracker import TrackerDetector

CAM = Camera(CameraIntrinsics(), default_cam2world())


def _disc_mask(shape, centre, r):
    m = np.zeros(shape, np.uint8)
    cv2.circle(m, (int(centre[0] * 16), int(centre[1] * 16)), int(r * 16), 255, -1,
               lineType=cv2.LINE_8, shift=4)
    return m


def test_fit_circle_exact_on_points():
    t = np.linspace(0, 2 * np.pi, 50, endpoint=False)
    pts = np.column_stack([100.3 + 17.2 * np.cos(t), 80.1 + 17.2 * np.sin(t)])
    cu, cv_, r = fit_circle(pts)
    assert (cu, cv_, r) == pytest.approx((100.3, 80.1, 17.2), abs=1e-9)
    assert fit_circle(pts[:2]) is None


def test_circle_fit_ignores_fingers_where_the_centroid_does_not():
    m = _disc_mask((200, 200), (100.0, 100.0), 30)
    # two "fingers" (background-coloured bars) across the right side of the ball
    m[88:96, 108:140] = 0
    m[104:112, 112:140] = 0
    blob = find_blobs(m, 10)[0]
    shape = ball_shape(blob, m.shape)
    err_centroid = math.hypot(blob.centroid[0] - 100, blob.centroid[1] - 100)
    err_fit = math.hypot(shape.centre[0] - 100, shape.centre[1] - 100)
    assert err_centroid > 2.0 and err_fit < 1.0 and abs(shape.radius - 30) < 1.5
    assert not shape.edge_clipped


def test_edge_clipped_ball_is_flagged_and_centred_outside_the_visible_part():
    m = _disc_mask((200, 200), (190.0, 100.0), 25)  # 15 px of 50 cut by the right edge
    blob = find_blobs(m, 10)[0]
    shape = ball_shape(blob, m.shape)
    assert shape.edge_clipped and shape.occluded
    assert abs(shape.centre[0] - 190) < 1.5 and abs(shape.centre[1] - 100) < 1.0
    assert blob.centroid[0] < 185  # the centroid of the visible part is 6+ px off


def test_streak_centre_radius_and_length():
    m = np.zeros((300, 200), np.uint8)
    cv2.rectangle(m, (90, 100), (109, 179), 255, -1)  # 20 px wide, 80 px tall core
    cv2.circle(m, (100, 100), 10, 255, -1)
    cv2.circle(m, (100, 180), 10, 255, -1)  # a stadium: r = 10, L = 80 along v
    blob = find_blobs(m, 10)[0]
    shape = ball_shape(blob, m.shape)
    assert shape.streak_px > 0 and shape.centre == pytest.approx((99.5, 140.0), abs=0.6)
    assert shape.radius == pytest.approx(10, rel=0.15)
    # L = 2 (a - b) is the equivalent ellipse's, an estimate of the 80 px travel
    assert 60 < shape.streak_px < 90


def test_range_from_radius_round_trip():
    f, R = 525.0, 0.035
    for D in (0.5, 1.0, 3.0, 8.0):
        r = f * R / math.sqrt(D * D - R * R)  # the sphere's silhouette radius
        assert range_from_radius(f, r, R) == pytest.approx(D, rel=1e-12)
    p = point_from_pixel(CAM.intrinsics.K, (319.5, 239.5), 2.0)
    assert p == pytest.approx([0, 0, 2.0])
    with pytest.raises(ValueError):
        range_from_radius(f, 0.0, R)


def test_score_terms_and_validation():
    sp = ScoreParams()
    terms = {"colour": 1, "shape": 1, "size": 1, "motion": 1, "track": 1}
    assert sp.total(terms) == pytest.approx(1.0)
    assert sp.size_term(20.0, 20.0) == 1.0
    assert sp.size_term(20.0 * math.exp(0.35), 20.0) == pytest.approx(math.exp(-0.5))
    assert sp.size_term(1.0, None) == 0.0 and sp.size_term(10.0, None) == 1.0
    assert sp.track_term(None, 10) == 0.5 and sp.track_term(10, 10) == pytest.approx(
        math.exp(-0.5))
    with pytest.raises(ValueError, match="sum to 1"):
        ScoreParams(w_colour=0.5)
    with pytest.raises(ValueError):
        ScoreParams(min_score=float("nan"))


def _ball_frame(centre, r=25, size=(480, 640)):
    """A grey frame with a saturated blue disc (the ``blue`` preset's colour) at ``centre``."""
    bgr = np.full((*size, 3), 128, np.uint8)
    bgr[_disc_mask(size, centre, r) > 0] = (200, 120, 60)
    return bgr


def test_ball_whose_centre_is_out_of_view_is_not_reported():
    # 20 px of a 50 px ball in view at the right edge: the fitted centre lies 5 px outside
    outside, inside = _ball_frame((644.0, 240.0)), _ball_frame((630.0, 240.0))
    assert TrackerDetector().start().detect(outside, None, CAM, 0.0) == []
    got = TrackerDetector().start().detect(inside, None, CAM, 0.0)
    assert len(got) == 1 and "edge_clipped" in got[0].flags and got[0].pixel[0] < 639.0
    kept = TrackerDetector(max_outside_px=50).start().detect(outside, None, CAM, 0.0)
    assert len(kept) == 1 and 641.0 < kept[0].pixel[0] < 647.0
    with pytest.raises(ValueError, match="max_outside_px"):
        TrackerDetector(max_outside_px=float("nan"))


def test_track_prediction_is_constant_acceleration():
    tr = TrackerDetector().start()
    g = 900.0  # px/s^2
    for k in range(5):
        t = k / 30
        tr.track.append((t, 100 + 300 * t, 400 - 500 * t + 0.5 * g * t * t, 10.0))
    u, v, sigma, vel = tr.predict(5 / 30)
    t = 5 / 30
    assert (u, v) == pytest.approx((100 + 300 * t, 400 - 500 * t + 0.5 * g * t * t), abs=1e-6)
    assert vel == pytest.approx((300, -500 + g * t), abs=1e-6) and sigma == 40.0


def test_external_predictor_sets_the_search_region():
    calls = []

    def predictor(t):
        calls.append(t)
        return (320.0, 240.0, 15.0)

    tr = TrackerDetector().start(predictor)
    bgr = np.full((480, 640, 3), 128, np.uint8)
    tr.detect(bgr, None, CAM, 0.5)
    assert calls == [0.5] and tr.predict(0.6)[:3] == (320.0, 240.0, 15.0)


@pytest.mark.slow
def test_tracker_keeps_blurred_balls_the_colour_detector_loses():
    """Two landing-grid throws at 30 Hz, 33 ms exposure (a full frame of blur)."""
    throws = grid_throws(150)[:2]
    sharp, blurred = blur_study([0.0, 0.033], throws)
    assert sharp.frames == blurred.frames >= 40
    assert sharp.color_rate == 1.0 and sharp.track_rate >= 0.97
    assert blurred.color_rate < 0.8 and blurred.track_rate >= 0.93
    assert blurred.track_rate - blurred.color_rate > 0.2
    assert blurred.track_wrong <= 1
