"""A recorded flight replayed through the simulator: its ball is the recording's fitted path."""

import numpy as np

from ballcatch.estimation.frame import align_to_minus_z
from ballcatch.io.flight_sources import Track
from ballcatch.io.flights import import_tracks
from ballcatch.pipeline import FrameClock
from ballcatch.robot import CYTON_3DOF, poses
from ballcatch.sim import SimConfig, simulate_trial
from ballcatch.sim.recorded import drag_ball, recorded_trial
from ballcatch.throws.hand import HandThrow


def _recorded_set():
    rng = np.random.default_rng(8)
    g_rec = np.array([0.05, 9.8, 0.2])  # a recording frame with gravity along +y
    rot = align_to_minus_z(g_rec).T  # ours -> recording
    th = HandThrow(t_r=1.7e9 + 0.3, p_r=np.array([1.0, -2.0, 1.5]), v_r=np.array([2.0, 5.0, 3.5]),
                   gravity=np.array([0.0, 0.0, -9.81]), k=0.035)
    t = 1.7e9 + np.arange(0, 0.95, 1 / 120.0)
    t = np.sort(t + np.abs(rng.normal(0, 8e-4, t.size)))
    p = th.ball(t) @ rot.T + rng.normal(0, 0.002, (t.size, 3))
    rec, quality, _ = import_tracks([Track(t, p, "synthetic")])
    assert len(rec) == 1
    return rec


def test_replayed_flight_is_the_fitted_path_within_the_fit_residual():
    rec = _recorded_set()
    trial = recorded_trial(rec, 0)
    # the fitted path, placed, against the placed recorded samples: the fit residual
    err = np.linalg.norm(trial.truth(trial.tau) - trial.samples, axis=1)
    assert np.sqrt(np.mean(err**2)) <= trial.rms * (1 + 1e-6) + 1e-9
    assert trial.rms < 0.006  # 2 mm noise per axis, 0.8 ms stamp jitter
    assert drag_ball(float(rec.k[0])).k == rec.k[0]
    # placement: flying towards -y, the last sample at the catch height above the base
    assert trial.v0[1] < 0 and abs(trial.v0[0]) < 1e-9
    np.testing.assert_allclose(trial.truth(trial.tau[-1:])[0], [0.0, 0.0, 0.1773], atol=1e-9)
    # the simulator's true ball at its frames is that path (its own RK4 at 1 ms)
    config = SimConfig(estimator="auto", clock=FrameClock(trial.rate), drag=trial.ball)
    result = simulate_trial(config, trial.p0, trial.v0, q0=poses(CYTON_3DOF)["standard"],
                            log=True, measurements=trial.measurements())
    t_frames, ball = result.logs["t"], result.logs["ball"]
    np.testing.assert_allclose(ball, trial.truth(t_frames), atol=1e-6)
    # the measurements are the recorded samples, in order, none twice, each at the first
    # frame at or after its own time
    valid = result.logs["valid"].astype(bool)
    got = result.logs["measured"][valid]
    idx = [int(np.argmin(np.linalg.norm(trial.samples - m, axis=1))) for m in got]
    np.testing.assert_allclose(got, trial.samples[idx], atol=0)
    assert idx == sorted(set(idx)) and len(idx) >= 0.9 * min(len(trial.tau), len(t_frames))
    lag = t_frames[valid] - trial.tau[idx]
    assert np.all(lag >= -1e-9) and np.all(lag < 1.0 / trial.rate + 2e-3)


def test_recorded_samples_keep_their_own_stamps():
    trial = recorded_trial(_recorded_set(), 0)
    hook = trial.measurements()
    frames = np.arange(0.0, trial.tau[-1] + 0.05, 1.0 / trial.rate)
    stamps, samples, bunched = [], [], 0
    for k, t in enumerate(frames):
        p, valid, stamp = hook(k, float(t), None)
        if p.ndim == 2:  # one sample (or none) this frame
            p, valid, stamp = p[:, None], valid[:, None], np.reshape(stamp, (1, 1))
        bunched += valid.shape[1] > 1
        for j in range(valid.shape[1]):
            if valid[0, j]:
                assert stamp[0, j] <= t + 1e-9
                stamps.append(stamp[0, j])
                samples.append(p[0, j])
    # every recorded sample exactly once, in order, with its recorded (jittered) time
    np.testing.assert_array_equal(stamps, trial.tau)
    np.testing.assert_array_equal(np.array(samples), trial.samples)
    assert np.ptp(np.diff(stamps)) > 1e-4
