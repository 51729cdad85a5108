"""auto switches to a clearly better candidate; release detection on synthetic throws."""

import numpy as np
import pytest

from ballcatch.estimation import AutoEstimator, make_estimator
from ballcatch.estimation.release import release_from_ball, release_from_hand
from ballcatch.throws.drag import drag_trajectory
from ballcatch.throws.hand import HandThrow, hand_track


def _foam_flights(n=6, rate=100.0, duration=0.7, noise=0.002):
    rng = np.random.default_rng(9)
    t = np.arange(0, duration, 1 / rate)
    p0 = np.tile([0.0, 3.0, 1.0], (n, 1))
    v0 = np.column_stack((rng.uniform(-0.5, 0.5, n), rng.uniform(-7, -5, n), rng.uniform(2, 4, n)))
    pos, _ = drag_trajectory(p0, v0, t, "foam")
    return t, pos + rng.normal(0, noise, pos.shape), pos


def _error_at_end(est, t, meas, truth, until=0.4):
    n = meas.shape[1]
    est.reset(n)
    for k in np.flatnonzero(t <= until):
        est.update(np.full(n, t[k]), meas[k], np.ones(n, bool))
    return np.linalg.norm(est.prediction().positions(np.full(n, t[-1])) - truth[-1], axis=1)


def test_auto_switches_to_the_clearly_better_candidate():
    # A foam ball: the tennis-k filter (the default here) is far off, the foam one is right.
    t, meas, truth = _foam_flights()
    auto = AutoEstimator({"tennis": make_estimator("ekf-drag"),
                          "foam": make_estimator("ekf-drag-foam")})
    e_auto = _error_at_end(auto, t, meas, truth)
    e_foam = _error_at_end(make_estimator("ekf-drag-foam"), t, meas, truth)
    e_tennis = _error_at_end(make_estimator("ekf-drag"), t, meas, truth)
    assert np.all(auto.selected == 1)
    assert np.mean(e_tennis) > 3 * np.mean(e_foam)
    np.testing.assert_allclose(e_auto, e_foam, rtol=1e-12)


@pytest.mark.parametrize("noise", [0.002, 0.03])
def test_auto_defaults_to_the_drag_ekf_on_camera_grade_noise(noise):
    """The batch fit's own noise estimate decides the default: at 2 mm (mocap grade) it is
    the batch fit, at 3 cm (RealSense grade) the gated adaptive EKF; the prediction is then
    exactly that candidate's (unless another one scores far better)."""
    t, meas, truth = _foam_flights(rate=40.0, noise=noise)
    n = meas.shape[1]
    auto = make_estimator("auto")
    noisy = noise > 0.008
    ekf = auto.names.index("ekf-drag-adapt+gate")
    auto.reset(n)
    for k in range(t.size):
        auto.update(np.full(n, t[k]), meas[k], np.ones(n, bool))
    sigma = np.sqrt(auto.candidates[0].noise_variance()[0])
    assert np.all(sigma > 0.008) == noisy and np.all(sigma < 0.008) == (not noisy)
    assert np.all(auto.default == (ekf if noisy else 0))
    own = make_estimator("ekf-drag-adapt+gate" if noisy else "batch-drag")
    own.reset(n)
    for k in range(t.size):
        own.update(np.full(n, t[k]), meas[k], np.ones(n, bool))
    same = auto.selected == auto.default
    assert same.any()  # (a foam ball: the score may still pick another candidate)
    np.testing.assert_array_equal(auto.prediction().coef[same], own.prediction().coef[same])
    # off: the batch fit stays the default whatever the noise
    off = make_estimator("auto", noisy_sigma=None)
    off.reset(n)
    off.update(np.full(n, t[0]), meas[0], np.ones(n, bool))
    assert np.all(off.default == 0)
    with pytest.raises(ValueError, match="noisy_sigma"):
        make_estimator("auto", noisy_sigma=-1.0)


def _throws(seed, n=100):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        elev, head = rng.uniform(0.3, 0.8), rng.uniform(0, 2 * np.pi)
        v = rng.uniform(5, 8) * np.array([np.cos(elev) * np.cos(head),
                                          np.cos(elev) * np.sin(head), np.sin(elev)])
        yield rng, HandThrow(t_r=1.7e9 + rng.uniform(0, 1), p_r=np.array([0.0, 3.0, 1.5]),
                             v_r=v, gravity=np.array([0.0, 0.0, -9.81]), k=0.03,
                             push=rng.uniform(0.15, 0.25), stop=rng.uniform(0.1, 0.2))


def test_release_from_a_noisy_hand_track_within_one_frame():
    # OpenNI-style right-hand frame: 30 Hz, 5 mm noise, random frame phase.
    frames = []
    for rng, throw in _throws(11):
        t, hand = hand_track(throw, rate=30.0, noise=0.005, rng=rng)
        frames.append((t[release_from_hand(t, hand)] - throw.t_r) * 30.0)
    assert np.mean(np.abs(frames) <= 1.0) >= 0.95


def test_release_from_the_ball_track_within_one_frame():
    # Motion capture: 120 Hz, 1.5 mm noise, the segment starts 0.1 s before the release.
    frames = []
    for rng, throw in _throws(12):
        t = throw.t_r - 0.1 + rng.random() / 120 + np.arange(72) / 120.0
        ball = throw.ball(t) + rng.normal(0, 0.0015, (t.size, 3))
        frames.append((t[release_from_ball(t, ball)] - throw.t_r) * 120.0)
    assert np.mean(np.abs(frames) <= 1.0) >= 0.95


def test_no_release_in_a_free_flight_segment():
    # A segment that starts after the release: index 0 (no knot is significant).
    found = []
    for rng, throw in _throws(13, n=40):
        t = throw.t_r + 0.02 + np.arange(72) / 120.0
        found.append(release_from_ball(t, throw.ball(t) + rng.normal(0, 0.0015, (t.size, 3))))
    assert np.mean(np.array(found) == 0) >= 0.9


def test_release_input_errors():
    with pytest.raises(ValueError, match="samples"):
        release_from_ball(np.arange(3.0), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="decrease"):
        release_from_hand(np.arange(10.0)[::-1], np.zeros((10, 3)))


def test_online_hand_tracker_reports_each_release_once():
    from ballcatch.estimation.release_online import HandReleaseTracker

    tracker = HandReleaseTracker()
    found, true = [], []
    t0 = 1.7e9
    for rng, throw in _throws(14, n=8):
        throw = HandThrow(t_r=t0 + 0.6, p_r=throw.p_r, v_r=throw.v_r, gravity=throw.gravity,
                          push=throw.push, stop=throw.stop)
        t, hand = hand_track(throw, rate=30.0, noise=0.005, rng=rng, before=0.6, after=1.4)
        true.append(throw.t_r)
        for tk, pk in zip(t, hand, strict=True):
            rel = tracker.push(tk, pk)
            if rel is not None:
                assert tk - rel >= tracker.window  # reported once a full window follows
                found.append(rel)
        t0 += 2.0
    assert len(found) == len(true)  # one report per throw, none while the hand rests
    assert np.all(np.abs(np.array(found) - np.array(true)) <= 1 / 30.0)
