"""Linear interpolation s(t) = s0 + t (s1 - s0)/T (SPEC §8)."""

import numpy as np
import pytest

from ballcatch.planning import LinearPlanner


def test_closed_form():
    traj = LinearPlanner(duration=2.0).plan([0.0, 1.0], [1.0, -1.0])
    t = np.array([0.0, 0.5, 2.0])
    pos, vel, acc = traj.sample(t)
    np.testing.assert_allclose(pos, [[0.0, 1.0], [0.25, 0.5], [1.0, -1.0]])
    np.testing.assert_allclose(vel, [[0.5, -1.0]] * 3)
    assert np.all(acc == 0)


def test_vmax_sets_duration_by_slowest_joint():
    traj = LinearPlanner(vmax=[1.0, 0.5]).plan([0.0, 0.0], [1.0, 1.0])
    assert traj.duration == pytest.approx(2.0)
    vpk, _ = traj.peaks()
    np.testing.assert_allclose(vpk, [0.5, 0.5])


def test_zero_motion_from_limits():
    traj = LinearPlanner(vmax=1.0).plan([0.3], [0.3])
    pos, vel, _ = traj.sample(np.array([0.0, 1.0]))
    assert traj.duration == 0.0 and np.all(pos == 0.3) and np.all(vel == 0.0)


def test_exactly_one_form():
    with pytest.raises(ValueError, match="exactly one of duration or vmax"):
        LinearPlanner()
    with pytest.raises(ValueError, match="exactly one"):
        LinearPlanner(duration=1.0, vmax=1.0)
