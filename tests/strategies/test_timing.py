"""The covariance timing test: variances against independent formulas, the gate's arithmetic."""

import warnings

import numpy as np
import pytest

from ballcatch.estimation import Prediction, StabilityTracker
from ballcatch.strategies import make_strategy
from ballcatch.strategies.timing import (
    CovarianceGate,
    WaitGate,
    axis_variance,
    capture_probability,
    perpendicular_variance,
    spare_time,
)


def _random_prediction(rng, n):
    coef = rng.normal(size=(n, 3, 3))
    a = rng.normal(size=(n, 3, 3, 3))
    cov = np.einsum("naij,nakj->naik", a, a) * 1e-4  # symmetric PSD per axis
    return Prediction(coef=coef, t_ref=rng.uniform(0, 1, n), ok=np.ones(n, bool), cov=cov)


def test_axis_variance_matches_position_std():
    rng = np.random.default_rng(1)
    pred = _random_prediction(rng, 7)
    t = pred.t_ref + rng.uniform(0, 0.8, 7)
    # Prediction.position_std is an independent (einsum) implementation.
    np.testing.assert_allclose(axis_variance(pred.cov, t - pred.t_ref),
                               pred.position_std(t) ** 2, rtol=1e-12, atol=1e-18)


def test_perpendicular_variance_by_hand():
    cov = np.zeros((2, 3, 3, 3))
    for axis, var in enumerate((1e-4, 4e-4, 9e-4)):
        cov[:, axis, 0, 0] = var  # constant per-axis position variance
    coef = np.zeros((2, 3, 3))
    coef[0, 0, 1] = 3.0  # trial 0 moves along x
    coef[1, 0, 1] = coef[1, 1, 1] = 2.0  # trial 1 along (1, 1, 0)/sqrt 2
    v = perpendicular_variance(coef, cov, np.zeros(2))
    # Along x: the y and z variances remain; along the diagonal: half of x and y, and z.
    np.testing.assert_allclose(v, [4e-4 + 9e-4, 0.5 * (1e-4 + 4e-4) + 9e-4], rtol=1e-12)
    assert np.all(perpendicular_variance(coef, None, np.zeros(2)) == 0)


def test_capture_probability_against_monte_carlo():
    rng = np.random.default_rng(2)
    perp_var, reach = 2 * 0.01**2, 0.012  # 1 cm sd on each perpendicular axis
    e = rng.normal(scale=0.01, size=(200_000, 2))
    mc = np.mean(np.hypot(e[:, 0], e[:, 1]) <= reach)
    assert capture_probability(np.array(reach), np.array(perp_var)) == pytest.approx(mc, abs=0.005)
    np.testing.assert_array_equal(capture_probability(np.array([0.01, -0.01, 0.0]),
                                                      np.zeros(3)), [1.0, 0.0, 0.0])


def test_capture_probability_of_a_vanishing_variance_is_one_without_warning():
    # A posterior that has collapsed (variance 1e-318 m², subnormal): r²/var overflows.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        p = capture_probability(np.array([0.01, 0.0]), np.array([1e-318, 1e-318]))
    np.testing.assert_array_equal(p, [1.0, 0.0])


def _still_prediction(n, sd):
    """Ball moving along y at 4 m/s with a constant per-axis position sd (m)."""
    coef = np.zeros((n, 3, 3))
    coef[:, 1, 1] = -4.0
    cov = np.zeros((n, 3, 3, 3))
    cov[:, :, 0, 0] = sd**2
    return Prediction(coef=coef, t_ref=np.zeros(n), ok=np.ones(n, bool), cov=cov)


def test_gate_compares_two_sigma_with_floor_plus_correction():
    # Perpendicular (x, z) variance 2 sd²: the test's spread is 2 sqrt(2) sd = 2.83 cm.
    pred = _still_prediction(3, 0.01)
    gate = CovarianceGate(3, 30.0, v_ref=0.5, floor=0.02, confirm=2)
    when, ok = np.full(3, 0.5), np.ones(3, bool)
    slack = np.array([0.0, 0.017, 0.016])  # allowances 2, 2.85, 2.8 cm
    assert not gate.update(pred, when, ok, slack).any()  # one frame < confirm
    np.testing.assert_array_equal(gate.update(pred, when, ok, slack), [False, True, False])
    # Latched: stays ready even when the test fails later.
    np.testing.assert_array_equal(gate.update(pred, when, ~ok, slack), [False, True, False])


def test_gate_restarts_the_count_on_a_bad_frame():
    pred = _still_prediction(1, 0.0)
    gate = CovarianceGate(1, 30.0, v_ref=0.5, confirm=3)
    one, none = np.ones(1, bool), np.zeros(1, bool)
    for ok in (one, one, none, one, one):
        assert not gate.update(pred, np.full(1, 0.5), ok, np.zeros(1))[0]
    assert gate.update(pred, np.full(1, 0.5), one, np.zeros(1))[0]


def test_spread_gate_is_the_spec_tracker_latched():
    rng = np.random.default_rng(3)
    pts = 0.003 * rng.normal(size=(12, 4, 3)).cumsum(axis=0)
    ok = rng.uniform(size=(12, 4)) > 0.1
    gate = WaitGate("spread", 4, 30.0, v_ref=0.45)
    ref, latched = StabilityTracker(4, 6), np.zeros(4, bool)
    pred = _still_prediction(4, 0.0)
    for k in range(12):
        latched |= ref.update(pts[k], ok[k])
        np.testing.assert_array_equal(gate.update(pred, pts[k], np.zeros(4), ok[k], None), latched)


def test_spare_time_of_a_straight_move():
    s = spare_time(np.array([[0.3, 0.4, 0.0]]), np.array([1.0]), np.zeros((1, 3)), 0.2, 0.5)
    assert s[0] == pytest.approx(0.8 - 1.0)


@pytest.mark.parametrize("name", ["closest-point", "time-aware", "hybrid", "uncertain"])
def test_unknown_stability_is_a_one_line_error(name):
    with pytest.raises(ValueError, match="unknown stability test 'x'; valid: spread, covariance"):
        make_strategy(name, "wait", stability="x")
