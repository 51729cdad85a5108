"""Posterior-sampled joint goals and the arrival-time error of the capture probability."""

import numpy as np
import pytest

from ballcatch.strategies import make_strategy
from ballcatch.strategies.posterior import coefficient_samples, expected_goal, standard_draws
from ballcatch.strategies.timing import GAUSS_HERMITE, arrival_std, capture_probability


def test_arrival_std_is_the_along_path_sd_over_the_speed():
    cov = np.zeros((2, 3, 3, 3))
    for axis, var in enumerate((1e-4, 4e-4, 9e-4)):
        cov[:, axis, 0, 0] = var
    coef = np.zeros((2, 3, 3))
    coef[0, 0, 1] = 2.0  # along x at 2 m/s: the x sd (1 cm) is 5 ms
    coef[1, 0, 1] = coef[1, 1, 1] = 3.0  # along (1, 1, 0)/sqrt 2 at 3 sqrt 2 m/s
    st = arrival_std(coef, cov, np.zeros((2, 1)))
    along1 = 0.5 * (1e-4 + 4e-4)
    np.testing.assert_allclose(st[:, 0], [0.01 / 2.0, np.sqrt(along1) / (3.0 * np.sqrt(2))],
                               rtol=1e-12)
    coef[:] = 0.0  # a ball that does not move has no arrival error to speak of
    assert np.all(arrival_std(coef, cov, np.zeros((2, 1))) == 0)


def test_gauss_hermite_rule_against_monte_carlo():
    # E P(R + v (m + Z s)) over Z ~ N(0, 1): the rule against 200k draws (sd 1e-3). The
    # integrand has a kink where the reach reaches 0, so five nodes are an approximation.
    m, s, var = 0.05, 0.04, 4e-4
    rule = sum(w * capture_probability(np.array(0.01 + 0.45 * (m + z * s)), np.array(var))
               for z, w in GAUSS_HERMITE)
    z = np.random.default_rng(1).standard_normal(200_000)
    mc = capture_probability(0.01 + 0.45 * (m + z * s), np.full(z.shape, var)).mean()
    assert abs(rule - mc) < 1e-2
    assert sum(w for _, w in GAUSS_HERMITE) == pytest.approx(1.0, abs=1e-12)


def test_coefficient_samples_have_the_covariance_and_none_without_it():
    rng = np.random.default_rng(2)
    a = rng.standard_normal((3, 3))
    cov = np.zeros((1, 3, 3, 3))
    cov[0, 1] = a @ a.T * 1e-2  # the y axis only
    coef = rng.standard_normal((1, 3, 3))
    s = coefficient_samples(coef, cov, standard_draws(40_000))
    np.testing.assert_allclose(s[0, :, 1].mean(axis=0), coef[0, 1], atol=1e-12)  # antithetic
    np.testing.assert_allclose(np.cov(s[0, :, 1].T), cov[0, 1], atol=4e-4)
    assert np.all(s[0, :, 0] == coef[0, 0]) and np.all(s[0, :, 2] == coef[0, 2])


def _one_joint_case(n_minus):
    """Arm at 0 (1 rad/s); the mean's goal +0.3 rad; n_minus of 16 sampled paths need
    -0.5 rad in 0.6 s, the rest +0.3 rad in 0.6 s."""
    q = np.zeros((1, 3))
    ms = np.ones((1, 3))
    q_mean = np.array([[0.3, 0.0, 0.0]])
    goals = np.zeros((1, 16, 3))
    goals[0, :, 0] = 0.3
    goals[0, :n_minus, 0] = -0.5
    when = np.full((1, 16), 0.6)
    return expected_goal(q, q_mean, goals, when, ms, 0.0, horizon=0.2, scale=0.02, margin=0.1)


def test_expected_goal_follows_the_mass_of_the_sampled_paths():
    # 14 of 16 paths need the other way: from +0.2 rad after 0.2 s, -0.5 takes 0.7 s > 0.6 s
    # left, from -0.2 it takes 0.3 s: the posterior goal turns the joint round.
    np.testing.assert_array_equal(_one_joint_case(14), [[-0.5, 0.0, 0.0]])
    # Half and half: turning gains the 8 paths below and loses the 8 above: keep the mean.
    np.testing.assert_array_equal(_one_joint_case(8), [[0.3, 0.0, 0.0]])
    # No spread: every sample is the mean's goal.
    np.testing.assert_array_equal(_one_joint_case(0), [[0.3, 0.0, 0.0]])


@pytest.mark.parametrize("bad", [{"posterior_samples": 3}, {"posterior_samples": -2},
                                 {"horizon": -0.1}, {"posterior_margin": np.nan}])
def test_bad_posterior_parameters_are_one_line_errors(bad):
    with pytest.raises(ValueError, match="must be"):
        make_strategy("uncertain", **bad)

