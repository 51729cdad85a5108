"""Cost of one estimator frame (update + prediction), alone and per trial in a big batch.

    python3 benchmarks/bench_estimators.py [--trials 12600] [--duration 0.6] [--rate 120]
                                           [--estimators ls,kf,ekf-drag] [--accuracy]

Grid throws with tennis-ball drag, noise 0.01 m. For every registered
estimator (or the ones named) prints the median time of ``update`` followed by
``prediction`` over the frames of a throw: for N = 1 (over 20 throws), and for
a batch of N trials (the grid repeated), divided by N. Medians of this run only.

``--accuracy`` prints instead the catch-point errors of docs/estimation.md:
the 315 grid throws with drag, samples up to 0.3 s, error of the predicted
position when the true ball descends through z = 0.1773 m; and the outlier
experiment (10 % of the frames from the 5th on 1 m off, 30 Hz, to 0.5 s).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from ballcatch.estimation import ESTIMATORS, make_estimator
from ballcatch.strategies.predictive import STUDY_HEIGHT
from ballcatch.throws import landing_grid, position, time_at_height
from ballcatch.throws.drag import drag_time_at_height, drag_trajectory


def frame_times(name: str, n: int, t: np.ndarray, seed: int = 0, index=None) -> list[float]:
    ts = landing_grid()
    idx = np.arange(n) % len(ts) if index is None else np.asarray(index)
    pos, _ = drag_trajectory(ts.p0[idx], ts.v[idx], t, "tennis")
    meas = pos + np.random.default_rng(seed).normal(0, 0.01, pos.shape)
    est = make_estimator(name)
    est.reset(idx.size)
    valid = np.ones(idx.size, bool)
    out = []
    for k in range(len(t)):
        tk = np.full(idx.size, t[k])
        t0 = time.perf_counter()
        est.update(tk, meas[k], valid)
        est.prediction()
        out.append(time.perf_counter() - t0)
    return out


def _catch_error(name, t, meas, t_c, p_c) -> tuple[float, int]:
    est = make_estimator(name)
    n = meas.shape[1]
    est.reset(n)
    for k in range(len(t)):
        est.update(np.full(n, t[k]), meas[k], np.ones(n, bool))
    err = np.linalg.norm(est.prediction().positions(t_c) - p_c, axis=1)
    return float(err.mean()), int(np.sum(getattr(est, "n_gated", 0)))


def accuracy() -> None:
    ts = landing_grid()
    print("catch-point error (m, mean over 315 grid throws), samples up to 0.3 s, z = 0.1773 m")
    print(f"{'ball':<7} {'rate':>5} {'noise':>6}  " + " ".join(f"{n:>11}" for n in
          ("ls", "ls-g", "kf", "rls-f0.98", "ekf-drag", "ekf-drag-k")))
    for ball in ("tennis", "foam"):
        t_c, p_c, _ = drag_time_at_height(ts.p0, ts.v, STUDY_HEIGHT, ball)
        for rate, noise in ((120, 0.0), (120, 0.01), (30, 0.01), (120, 0.025)):
            t = np.arange(0, 0.3 + 1e-9, 1 / rate)
            pos, _ = drag_trajectory(ts.p0, ts.v, t, ball)
            meas = pos + np.random.default_rng(31).normal(0, noise, pos.shape)
            names = ["ls", "ls-g", "kf", "rls-f0.98",
                     "ekf-drag" + ("-foam" if ball == "foam" else ""), "ekf-drag-k"]
            errs = [_catch_error(n, t, meas, t_c, p_c)[0] for n in names]
            print(f"{ball:<7} {rate:>5} {noise:>6}  " + " ".join(f"{e:>11.4f}" for e in errs))
    print("\ngross outliers: 10 % of frames from the 5th on 1 m off; 30 Hz, noise 0.01 m, to 0.5 s")
    rng = np.random.default_rng(41)
    t = np.arange(0, 0.5 + 1e-9, 1 / 30)
    for drag in (False, True):
        if drag:
            truth, _ = drag_trajectory(ts.p0, ts.v, t, "tennis")
            t_c, p_c, _ = drag_time_at_height(ts.p0, ts.v, STUDY_HEIGHT, "tennis")
            pairs = (("ekf-drag", "ekf-drag+gate"), ("ekf-drag-k", "ekf-drag-k+gate"))
        else:
            truth = position(ts.p0[None], ts.v[None], np.broadcast_to(t[:, None], (len(t), 315)))
            t_c, _ = time_at_height(ts.p0, ts.v, STUDY_HEIGHT)
            p_c = position(ts.p0, ts.v, t_c)
            pairs = (("ls", "ls+gate"), ("ls-g", "ls-g+gate"), ("rls", "rls+gate"),
                     ("kf", "kf+gate"))
        clean = truth + rng.normal(0, 0.01, truth.shape)
        out = rng.random(truth.shape[:2]) < 0.1
        out[:4] = False
        d = rng.normal(size=truth.shape)
        dirty = np.where(out[..., None], clean + d / np.linalg.norm(d, axis=-1, keepdims=True),
                         clean)
        for plain, gated in pairs:
            e_c, _ = _catch_error(plain, t, clean, t_c, p_c)
            e_d, _ = _catch_error(plain, t, dirty, t_c, p_c)
            e_g, n_g = _catch_error(gated, t, dirty, t_c, p_c)
            e_gc, n_gc = _catch_error(gated, t, clean, t_c, p_c)
            print(f"{plain:<11} clean {e_c:.4f}  with outliers {e_d:.4f}  | {gated:<16} "
                  f"with outliers {e_g:.4f} (gated {n_g} of {out.sum()} outliers)  "
                  f"clean {e_gc:.4f} (gated {n_gc} good)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=12600)
    ap.add_argument("--duration", type=float, default=0.6, help="s of flight fed (default 0.6)")
    ap.add_argument("--rate", type=float, default=120.0)
    ap.add_argument("--estimators", default=",".join(ESTIMATORS))
    ap.add_argument("--accuracy", action="store_true", help="print catch-point errors instead")
    args = ap.parse_args()
    if args.accuracy:
        accuracy()
        return
    names = [s for s in args.estimators.split(",") if s]
    t = np.arange(0.0, args.duration + 1e-9, 1.0 / args.rate)
    print(f"update + prediction per frame, {args.rate:g} Hz, frames 0..{args.duration:g} s, "
          f"tennis drag, noise 0.01 m (medians over frames)")
    print(f"{'estimator':<18} {'N=1 µs':>10} {f'N={args.trials} µs/trial':>20} {'ms/frame':>10}")
    for name in names:
        single = []
        for i in range(20):
            single += frame_times(name, 1, t, seed=i, index=[(i * 16) % 315])
        batch = frame_times(name, args.trials, t)
        med1 = statistics.median(single) * 1e6
        medn = statistics.median(batch)
        print(f"{name:<18} {med1:>10.1f} {medn / args.trials * 1e6:>20.3f} {medn * 1e3:>10.2f}",
              flush=True)


if __name__ == "__main__":
    main()
