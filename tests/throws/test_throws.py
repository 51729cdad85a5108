"""Projectile model, landing grid and its ranges (SPEC §4)."""

import math

import numpy as np
import pytest

from ballcatch.throws import (
    G,
    angles_from_velocity,
    landing_grid,
    position,
    random_throws,
    time_at_height,
    velocity_from_angles,
)


def test_grid_lands_where_it_should():
    ts = landing_grid()
    assert len(ts) == 315
    np.testing.assert_allclose(position(ts.p0, ts.v, np.ones(315)), ts.landing, atol=1e-12)
    assert sorted(set(ts.landing[:, 0].round(6))) == pytest.approx(np.linspace(-0.7, 0.7, 15))
    assert sorted(set(ts.landing[:, 1].round(6))) == pytest.approx(np.linspace(-1, 1, 21))


def _expected_ranges(y_lo, y_hi):
    # By hand from SPEC §4 with start (0, 4, 0), T = 1 s: vz = g/2 for every throw;
    # vy (towards the robot) = 4 - yl, vx = xl. Extremes sit at grid corners/edges.
    vz = G / 2
    vy_min, vy_max = 4 - y_hi, 4 - y_lo
    phi_min = math.degrees(math.atan2(vy_min, 0.7))
    theta_min = math.degrees(math.atan2(vz, math.hypot(0.7, vy_max)))
    theta_max = math.degrees(math.atan2(vz, vy_min))
    v0_min = math.hypot(vy_min, vz)
    v0_max = math.sqrt(0.49 + vy_max**2 + vz**2)
    return phi_min, 180 - phi_min, theta_min, theta_max, v0_min, v0_max


@pytest.mark.parametrize("y_range", [(-1.0, 1.0), (-0.7, 1.3)])
def test_grid_ranges_reference(y_range):
    r = landing_grid(y_range).ranges()
    phi_lo, phi_hi, th_lo, th_hi, v_lo, v_hi = _expected_ranges(*y_range)
    assert r["phi_deg"] == pytest.approx([phi_lo, phi_hi], abs=1e-9)
    assert r["theta_deg"] == pytest.approx([th_lo, th_hi], abs=1e-9)
    assert r["v0_m_s"] == pytest.approx([v_lo, v_hi], abs=1e-9)


def test_centred_grid_numbers():
    r = landing_grid().ranges()
    assert r["phi_deg"] == pytest.approx([76.866, 103.134], abs=1e-3)
    assert r["theta_deg"] == pytest.approx([44.173, 58.549], abs=1e-3)
    assert r["v0_m_s"] == pytest.approx([5.750, 7.039], abs=1e-3)


def test_angle_round_trip():
    rng = np.random.default_rng(0)
    v0, th, ph = rng.uniform(3, 8, 100), rng.uniform(0.1, 1.2, 100), rng.uniform(1.0, 2.1, 100)
    v = velocity_from_angles(v0, th, ph)
    a, b, c = angles_from_velocity(v)
    np.testing.assert_allclose(a, v0)
    np.testing.assert_allclose(b, th)
    np.testing.assert_allclose(c, ph)
    # phi = 90 deg flies straight at the robot (towards -y).
    np.testing.assert_allclose(velocity_from_angles(5, 0, math.pi / 2), [0, -5, 0], atol=1e-12)


def test_time_at_height():
    t, ok = time_at_height(np.array([0, 4, 0.0]), np.array([0, -3, G / 2]), 0.0)
    assert ok and t == pytest.approx(1.0)
    _, ok = time_at_height(np.array([0, 4, 0.0]), np.array([0, -3, 1.0]), 5.0)
    assert not ok


def test_random_throws_seeded():
    a = random_throws(50, np.random.default_rng(5))
    b = random_throws(50, np.random.default_rng(5))
    np.testing.assert_array_equal(a.v, b.v)
    v0, th, ph = a.angles()
    assert (v0 >= 4).all() and (v0 <= 7).all()
    assert (np.degrees(ph) >= 80).all() and (np.degrees(ph) <= 100).all()


def test_bad_grid_range():
    with pytest.raises(ValueError, match="LO < HI"):
        landing_grid((1.0, -1.0))
