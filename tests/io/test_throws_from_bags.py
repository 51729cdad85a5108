"""Throw segmentation and outlier rejection: synthetic streams with known answers, real bags."""

from __future__ import annotations

import numpy as np
import pytest

from ballcatch.io.throws_from_bags import (
    G,
    SegmentationParams,
    SegmentKind,
    segment_stream,
    summarize,
    throws_in_bag,
)

GRAVITY = np.array([0.0, 0.0, -G])


def flight(t: np.ndarray, p0, v0, acc=GRAVITY) -> np.ndarray:
    """Closed-form ballistic positions (len(t), 3)."""
    dt = (t - t[0])[:, None]
    return np.asarray(p0) + np.asarray(v0) * dt + 0.5 * np.asarray(acc) * dt**2


def synthetic_stream(rng: np.random.Generator, noise: float = 0.01):
    """Rest (20 samples) -> throw A (15) -> 1 s pause -> throw B (18), 30 Hz, with outliers.

    Outliers: one sample 3 m off just before throw A (the "first sample metres
    away" of the real data) and one 0.6 m off in the middle of throw B.
    """
    dt = 1.0 / 30.0
    t_rest = np.arange(20) * dt
    p_rest = np.tile([0.2, 3.0, 1.0], (20, 1))
    t_out = t_rest[-1] + dt
    p_out = np.array([[2.5, -1.0, 3.5]])
    t_a = t_out + dt + np.arange(15) * dt
    p_a = flight(t_a, [0.0, 3.5, 1.5], [0.1, -4.0, 3.0])
    t_b = t_a[-1] + 1.0 + np.arange(18) * dt
    p_b = flight(t_b, [0.3, 3.8, 1.2], [-0.2, -5.0, 2.5])
    p_b[9] += [0.0, 0.0, 0.6]
    t = np.concatenate((t_rest, [t_out], t_a, t_b))
    p = np.concatenate((p_rest, p_out, p_a, p_b))
    p = p + rng.normal(scale=noise, size=p.shape)
    index = {"rest": np.arange(20), "outlier": 20, "a": 21 + np.arange(15),
             "b": 36 + np.arange(18)}
    return t, p, index


def test_synthetic_stream_segments_exactly():
    t, p, index = synthetic_stream(np.random.default_rng(3))
    seg = segment_stream(t, p)
    kinds = [s.kind for s in seg.segments]
    assert kinds == [SegmentKind.STATIC, SegmentKind.THROW, SegmentKind.THROW]
    rest, a, b = seg.segments
    np.testing.assert_array_equal(rest.indices, index["rest"])
    np.testing.assert_array_equal(a.indices, index["a"])
    np.testing.assert_array_equal(b.indices, np.delete(index["b"], 9))
    np.testing.assert_array_equal(b.rejected, [index["b"][9]])
    assert a.rejected.size == 0
    np.testing.assert_array_equal(seg.outliers, [index["outlier"], index["b"][9]])
    for s in (a, b):
        assert (s.gravity_axis, s.gravity_sign) == (2, -1)
        assert s.rms < 0.03 and s.ballistic_rms < 0.03  # noise 1 cm per axis: ~1.7 cm 3-D
        np.testing.assert_allclose(s.acceleration, GRAVITY, atol=1.5)
    report = summarize(seg, bag="synthetic")
    assert (report.n_throws, report.n_static_segments, report.n_static_samples,
            report.n_outliers) == (2, 1, 20, 2)
    assert [th.n_samples for th in report.throws] == [15, 17]
    assert [th.n_rejected for th in report.throws] == [0, 1]
    assert report.throws[0].t_start == 0.0
    assert report.throws[1].t_start == pytest.approx(t[index["b"][0]] - t[index["a"][0]])


def test_noise_free_throw_is_recovered_exactly():
    t = 5.0 + np.sort(np.random.default_rng(0).uniform(0.0, 0.8, size=25))  # irregular
    acc = np.array([0.0, -G, 0.0])  # gravity along -y: axes are the data's, not ours
    p = flight(t, [1.0, 0.5, -2.0], [0.3, 2.0, 4.0], acc)
    (s,) = segment_stream(t, p).segments
    assert s.kind is SegmentKind.THROW and s.n_samples == 25 and s.t0 == t[0]
    np.testing.assert_allclose(s.coeffs, [[1.0, 0.5, -2.0], [0.3, 2.0, 4.0], acc], atol=1e-7)
    assert s.rms < 1e-9 and s.ballistic_rms < 1e-9
    assert (s.gravity_axis, s.gravity_sign) == (1, -1)
    np.testing.assert_allclose(s.position(t), p, atol=1e-9)


def test_order_and_nan_do_not_change_the_answer():
    t, p, _ = synthetic_stream(np.random.default_rng(11))
    ref = segment_stream(t, p)
    perm = np.random.default_rng(5).permutation(t.size)
    t2, p2 = t[perm].copy(), p[perm].copy()
    bad = int(np.flatnonzero(perm == 30)[0])  # a sample of throw A becomes NaN
    p2[bad, 1] = np.nan
    seg = segment_stream(t2, p2)
    assert [s.kind for s in seg.segments] == [s.kind for s in ref.segments]
    for s, r in zip(seg.segments, ref.segments, strict=True):
        expect = set(r.indices.tolist()) - {30}
        assert set(perm[s.indices].tolist()) == expect  # indices refer to the input arrays
    assert set(perm[seg.outliers].tolist()) == set(ref.outliers.tolist()) | {30}


def test_a_corrupted_huge_coordinate_is_an_outlier_without_overflow():
    """A bag value of 1e200 m (a flipped exponent) would overflow the squared distances."""
    t, p, _ = synthetic_stream(np.random.default_rng(11))
    ref = segment_stream(t, p)
    p2 = p.copy()
    p2[30, 0] = 1e200
    with np.errstate(all="raise"):
        seg = segment_stream(t, p2)
    assert 30 in seg.outliers.tolist()
    for s, r in zip(seg.segments, ref.segments, strict=True):
        assert set(s.indices.tolist()) == set(r.indices.tolist()) - {30}


def test_a_gap_longer_than_max_gap_splits_one_parabola_into_two():
    t = np.concatenate((np.arange(10), 10 + 12 + np.arange(10))) / 30.0  # 0.4 s gap
    p = flight(t, [0.0, 0.0, 2.0], [0.0, -3.0, 4.0])
    assert len(segment_stream(t, p).throws) == 2
    assert len(segment_stream(t, p, SegmentationParams(max_gap_s=0.5)).throws) == 1


def test_too_few_samples_give_no_segment_and_all_outliers():
    t = np.arange(7) / 30.0
    seg = segment_stream(t, flight(t, [0, 0, 1], [0, -4, 2]))
    assert seg.segments == () and seg.outliers.tolist() == list(range(7))
    empty = segment_stream(np.zeros(0), np.zeros((0, 3)))
    assert empty.segments == () and empty.n_samples == 0 and empty.outliers.size == 0


def test_bad_inputs_are_rejected():
    with pytest.raises(ValueError, match=r"positions \(N, 3\)"):
        segment_stream(np.zeros(4), np.zeros((4, 2)))
    with pytest.raises(ValueError, match="gate_m"):
        SegmentationParams(gate_m=0.0)
    with pytest.raises(ValueError, match="min_samples"):
        SegmentationParams(min_samples=2)


# --- the real recordings ----------------------------------------------------------

#: The two recording set-ups, seen in the data: in bags 2-8 the ball flies along -y
#: and falls along +z; in bags 13-22 it flies along -z and falls along -y.
SESSION_GRAVITY = {**{f"ball_tracking_data_{i}": ("z", 1) for i in range(2, 9)},
                   **{f"ball_tracking_data_{i}": ("y", -1) for i in range(13, 23)}}


@pytest.fixture(scope="module")
def real_results(realsense_bags):
    return {name: throws_in_bag(path) for name, path in realsense_bags.items()}


def test_empty_real_bag_gives_nothing(real_results):
    seg, report = real_results["ball_tracking_data"]
    assert report.n_samples == 0 and report.n_throws == 0 and report.n_outliers == 0


def test_every_real_sample_is_accounted_for_once(real_results):
    for seg, report in real_results.values():
        parts = [s.indices for s in seg.segments] + [seg.outliers]
        every = np.concatenate(parts) if parts else np.zeros(0, int)
        assert np.array_equal(np.sort(every), np.arange(report.n_samples))
        for s in seg.segments:
            assert set(s.rejected.tolist()) <= set(seg.outliers.tolist())


def test_real_throws_are_free_fall_along_the_sessions_gravity(real_results):
    n_throws = 0
    for name, (seg, _) in real_results.items():
        for s in seg.throws:
            n_throws += 1
            # RealSense noise on a flying ball: the free fit's RMS is 2.6-7.5 cm over
            # the throws found (a ball at rest: 1-2 cm); 8 cm bounds it
            assert s.rms < 0.08, (name, s.rms)
            # gravity: the best fixed-g axis is the set-up's, and the free (9-parameter)
            # fit finds |a| of the order of g along it without being told
            assert ("xyz"[s.gravity_axis], s.gravity_sign) == SESSION_GRAVITY[name], name
            a = s.acceleration[s.gravity_axis] * s.gravity_sign
            assert 0.75 * G < a < 1.65 * G, (name, s.acceleration)
    assert n_throws == 14  # 6 in bags 2-8, 8 in bags 13-22 (docs/ros.md lists them)


def test_first_sample_metres_away_is_rejected(real_results, realsense_bags):
    from ballcatch.io.bags import read_points

    for name in ("ball_tracking_data_3", "ball_tracking_data_15", "ball_tracking_data_21"):
        p = read_points(realsense_bags[name]).positions
        assert np.linalg.norm(p[1] - p[0]) > 0.29  # the recorded jump
        seg, _ = real_results[name]
        assert 0 in seg.outliers and seg.throws[0].indices[0] > 0


def test_real_bag_with_ball_at_rest_around_its_throw(real_results):
    seg, report = real_results["ball_tracking_data_2"]
    assert report.n_throws == 1 and report.n_static_segments == 2
    throw = seg.throws[0]
    assert all(s.t_end < throw.t0 or s.t0 > throw.t_end for s in seg.static)
    # at rest means at rest: the static fits barely move and fit to 2 cm
    for s in seg.static:
        assert s.rms < 0.02 and np.linalg.norm(s.coeffs[1]) < 0.1
