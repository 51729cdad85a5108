"""A sample delivered after its own time (a recorded sample at the next frame) reaches the
estimator with its own stamp: on a noise-free parabola the prediction is then exact, while
the frame instant as its time would bend the fit."""

import numpy as np

from ballcatch.pipeline import FrameClock, initial, on_frame
from ballcatch.robot import STANDARD_POSE
from ballcatch.sim import SimConfig

G = np.array([0.0, 0.0, -9.81])


def _path(t):
    p0, v0 = np.array([0.1, 2.5, 1.0]), np.array([0.2, -5.5, 2.5])
    t = np.asarray(t, float)[..., None]
    return p0 + v0 * t + 0.5 * G * t * t


def _run(own_stamps: bool):
    config = SimConfig(estimator="ls", clock=FrameClock(50.0)).pipeline
    state = initial(config, 1, STANDARD_POSE[None], None)
    rng = np.random.default_rng(3)
    for k in range(12):
        t_frame = k / 50.0
        t_sample = t_frame - rng.uniform(0.0, 0.015)  # taken up to 15 ms before the frame
        state, _ = on_frame(state, t_frame, _path([t_sample]), np.ones(1, bool),
                            STANDARD_POSE[None],
                            t_measured=np.array([t_sample]) if own_stamps else None)
    tq = np.array([0.6])
    return float(np.linalg.norm(state.estimator.prediction().positions(tq)[0] - _path(tq)[0]))


def test_own_stamps_keep_the_fit_exact():
    assert _run(own_stamps=True) < 1e-9
    assert _run(own_stamps=False) > 1e-3  # stamped at the frame: the path is bent
