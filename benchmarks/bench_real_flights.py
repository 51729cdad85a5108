"""Estimators on real and realistic flights: error at the last sample after 0.15/0.25/0.35 s.

    python3 benchmarks/bench_real_flights.py [--bags DIR] [--throws SET.npz] [--synthetic 60]
                                             [--seed 1] [--estimators ls,kf,auto] [--release]
                                             [--gravity release|whole]
                                             [--noise 0.0015] [--rate 120,250]

Data sets:

* ``bags``: the shared real bags (``../shared/data/realsense_throws`` by default, or
  ``$BALLCATCH_SHARED_DATA/realsense_throws``),
  imported as by ``ballcatch throws import --gravity-pool cluster``; or ``--throws``
  an imported throw set.
* ``synthetic``: ``--synthetic`` seeded flights with the artefacts of real
  recordings (:mod:`ballcatch.throws.artefacts`: release phase, receive-time
  jitter and gaps, drag 1–2.5x tennis, tilted or arbitrary gravity, 1.5 mm
  noise, 0.5 % outliers, clock near 1.7e9 s). Gravity per flight is *fitted*
  as ``ballcatch throws import`` does it — on the samples from the detected
  release on (:func:`ballcatch.estimation.release.release_from_ball`,
  :func:`ballcatch.throws.flight_fit.fit_flight_model`), not taken from the
  generator. ``--gravity whole`` fits it on the whole segment, release phase
  included (the benchmark before the batch fit: the hand's push tilts that
  fit by 1.7° median, 5.1° p90, against 0.24° / 1.2° from the release).

Each flight is rotated so that its (fitted) gravity is −z — the estimators are
frame-invariant (tests), so this equals running them with ``gravity=`` in the
recording frame — and fed from its first sample (release phase included)
unless ``--release``, which starts it at the ball-track release
(:func:`ballcatch.estimation.release.release_from_ball`). Error: the distance
between the prediction made from the samples up to t_first + h and the last
sample of the flight (synthetic: its true position), for flights whose last
sample is after the cut. Prints median / p90 / max (m) per estimator and h over
the flights with a prediction, their count and the count without one ("none":
too few samples before the cut), and
for every gated estimator the ratio of its median and p90 to its ungated
version's at each h. ``ls`` is the plain parabola fit.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from ballcatch.estimation import ESTIMATORS, align_to_minus_z
from ballcatch.estimation.flights import pad_flights, predictions_at
from ballcatch.estimation.release import release_from_ball
from ballcatch.throws.artefacts import ArtefactParams, artefact_flights
from ballcatch.throws.flight_fit import fit_flight_model

HORIZONS = (0.15, 0.25, 0.35)
BAGS = Path(os.environ.get("BALLCATCH_SHARED_DATA", Path(__file__).resolve().parents[2]
                           / "shared" / "data")) / "realsense_throws"


def bag_set(bags: Path, throws: str | None):
    """(t (F, M), xyz (F, M, 3) our frame, target (F, 3) = the last sample)."""
    from ballcatch.throws.recorded import RecordedFlights

    if throws:
        rec = RecordedFlights.load(throws)
    else:
        from ballcatch.io.flight_sources import read_track
        from ballcatch.io.flights import import_tracks

        tracks = [read_track(p) for p in sorted(bags.glob("ball_tracking_data*"))]
        rec, _, _ = import_tracks(tracks, pool="cluster")
    n = rec.n_samples
    target = rec.xyz[np.arange(len(rec)), n - 1]
    return rec.t, rec.xyz, target


def synthetic_set(n: int, seed: int, gravity: str = "release", params=None):
    a = artefact_flights(n, seed=seed, params=params)
    m = np.sum(np.isfinite(a.t), axis=1)
    flights, targets = [], []
    for f in range(n):
        t, p = a.t[f, : m[f]], a.xyz[f, : m[f]]
        r = release_from_ball(t, p) if gravity == "release" else 0
        g = fit_flight_model(t[r:] - t[r], p[r:]).gravity
        rot = align_to_minus_z(g)
        flights.append((t, p @ rot.T))
        targets.append(rot @ a.truth[f, m[f] - 1])
    t, xyz = pad_flights(flights)
    return t, xyz, np.array(targets)


def trim_release(t: np.ndarray, xyz: np.ndarray):
    flights = []
    for f in range(t.shape[0]):
        ok = np.isfinite(t[f])
        tf, pf = t[f, ok], xyz[f, ok]
        r = release_from_ball(tf, pf) if tf.size >= 7 else 0
        flights.append((tf[r:], pf[r:]))
    return pad_flights(flights)


def errors(name: str, t: np.ndarray, xyz: np.ndarray, target: np.ndarray, t0: np.ndarray):
    """(F, H) errors (m; NaN where the flight ends before the cut)."""
    n = np.sum(np.isfinite(t), axis=1)
    t_last = t[np.arange(t.shape[0]), n - 1]
    cuts = t0[:, None] + np.array(HORIZONS)
    preds = predictions_at(name, t, xyz, cuts)
    out = np.full((t.shape[0], len(HORIZONS)), np.nan)
    for k, pr in enumerate(preds):
        e = np.linalg.norm(pr.positions(t_last) - target, axis=1)
        e = np.where(pr.ok, e, np.inf)
        out[:, k] = np.where(t_last > cuts[:, k], e, np.nan)
    return out


def report(label: str, t, xyz, target, t0, names) -> dict[str, np.ndarray]:
    print(f"\n## {label}: {t.shape[0]} flights; error at the last sample (m), median / p90 / max")
    print(f"{'estimator':22s}" + "".join(f"| after {h:.2f} s (n)          " for h in HORIZONS))
    res = {}
    for name in names:
        t_start = time.perf_counter()
        e = errors(name, t, xyz, target, t0)
        res[name] = e
        cells = []
        for k in range(len(HORIZONS)):
            v = e[:, k][np.isfinite(e[:, k])]
            none = int(np.sum(np.isinf(e[:, k])))
            cells.append((f"| {np.median(v):.3f} {np.percentile(v, 90):.3f} {v.max():6.3f} "
                          if v.size else "| -                 ") + f"({v.size:3d}, {none} none) ")
        print(f"{name:22s}" + "".join(cells) + f"  [{time.perf_counter() - t_start:.1f} s]",
              flush=True)
    gated = [n for n in names if n.endswith("+gate") and n[:-5] in res]
    if gated:
        print("gated / ungated (median, p90) per horizon:")
        for g in gated:
            ratios = []
            for k in range(len(HORIZONS)):
                a, b = res[g][:, k], res[g[:-5]][:, k]
                a, b = a[np.isfinite(a)], b[np.isfinite(b)]
                ratios.append(f"{np.median(a) / np.median(b):.2f} "
                              f"{np.percentile(a, 90) / np.percentile(b, 90):.2f}")
            print(f"  {g:20s} " + " | ".join(ratios))
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bags", type=Path, default=BAGS)
    ap.add_argument("--throws", help="an imported throw set instead of the shared bags")
    ap.add_argument("--synthetic", type=int, default=60, help="synthetic flights (0 = none)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--estimators", default=",".join(ESTIMATORS))
    ap.add_argument("--release", action="store_true", help="start at the detected release")
    ap.add_argument("--gravity", choices=("release", "whole"), default="release",
                    help="fit each synthetic flight's gravity from its detected release on "
                         "(as throws import does) or over the whole segment")
    ap.add_argument("--noise", type=float, default=ArtefactParams.noise,
                    help="synthetic flights' measurement noise (m per axis; RealSense-grade "
                         "bags: about 0.02-0.05)")
    ap.add_argument("--rate", default=",".join(f"{r:g}" for r in ArtefactParams.rate),
                    help="synthetic flights' sample-rate range LO,HI (Hz; the bags: 28,55)")
    args = ap.parse_args()
    lo, hi = (float(x) for x in args.rate.split(","))
    params = ArtefactParams(noise=args.noise, rate=(lo, hi))
    names = [s for s in args.estimators.split(",") if s]
    sets = []
    if args.throws or args.bags.is_dir():
        sets.append(("shared bags", *bag_set(args.bags, args.throws)))
    if args.synthetic:
        sets.append((f"synthetic artefact set (seed {args.seed}, noise {args.noise:g} m, "
                     f"{lo:g}-{hi:g} Hz)",
                     *synthetic_set(args.synthetic, args.seed, args.gravity, params)))
    for label, t, xyz, target in sets:
        t0 = t[:, 0].copy()
        if args.release:
            t, xyz = trim_release(t, xyz)
            label += ", from the detected release"
        report(label, t, xyz, target, t0, names)


if __name__ == "__main__":
    main()
