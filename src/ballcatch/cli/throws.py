"""``ballcatch throws``: the study's throw set and its ranges of phi, theta, v0;
``ballcatch throws import FILE... --out THROWS.npz``: recorded flights -> a throw set."""

from __future__ import annotations

from ballcatch.cli.common import (
    OneLineParser,
    UsageError,
    finite_float,
    positive_float,
    print_json,
    to_jsonable,
    writable_output,
)
from ballcatch.throws import GRID_Y_RANGES, landing_grid


def register(sub) -> None:
    p = sub.add_parser("throws", help="print the landing-grid throw set and its ranges",
                       description="The 15 x 21 landing grid (SPEC §4): start (0, 4, 0), flight "
                       "time 1 s, landing at z = 0 with x in [-0.7, 0.7] and y in the given "
                       "range; prints the count and the ranges of phi, theta (deg) and v0 (m/s).")
    p.add_argument("--y-range", nargs=2, type=finite_float, metavar=("LO", "HI"),
                   default=GRID_Y_RANGES["centred"],
                   help="landing y range in m (default -1 1; the shifted set is -0.7 1.3)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)
    sub_t = p.add_subparsers(dest="throws_command", metavar="SUBCOMMAND",
                             parser_class=OneLineParser)
    imp = sub_t.add_parser(
        "import", help="recorded ball tracks -> a throw set (.npz) and a quality table",
        description="Read ball tracks (CSV, .npz, ROS 1 .bag, ROS 2 bag folder), cut them "
        "into flights (segmentation, outlier rejection, release detection), fit gravity per "
        "file (never assumed) and rotate it to -z, fit each flight's drag; print one quality "
        "line per flight and write the flights (docs/real_flights.md).")
    imp.add_argument("files", nargs="+", metavar="FILE")
    imp.add_argument("--out", required=True, metavar="THROWS.npz", help="output throw set")
    imp.add_argument("--topic", help="bag topic (PointStamped/PoseStamped); default: guessed")
    imp.add_argument("--columns", metavar="T,X,Y,Z",
                     help="CSV columns by name or 0-based index (time may be SEC:NSEC)")
    imp.add_argument("--time-scale", type=positive_float, default=1.0,
                     help="CSV time unit in s (1e-3 for ms; default 1)")
    imp.add_argument("--skip-rows", type=int, default=0, help="CSV lines to skip first")
    imp.add_argument("--gravity-pool", choices=("file", "cluster", "all"), default="file",
                     help="files sharing one gravity fit: each its own (default), clusters of "
                     "files agreeing within 45 deg, or all")
    imp.add_argument("--json", action="store_true", help="machine-readable output")
    imp.set_defaults(func=run_import)
    rep = sub_t.add_parser(
        "study", help="every flight of an imported throw set through the simulator",
        description="Replay each recorded flight (sim.recorded: fitted path as the ball, the "
        "recorded samples as measurements at the recording's rate) under every combination "
        "of the given strategies, timings and estimators; prints flights caught and the "
        "closest approach, beside the flights any motion within the arm's limits could catch "
        "(from the first sample, and from the estimator's first prediction).")
    rep.add_argument("throws", metavar="THROWS.npz")
    rep.add_argument("--strategies", default="closest-point,time-aware,uncertain",
                     help="comma-separated (default: the source's baseline and our two best)")
    rep.add_argument("--timings", default="at-once", help="comma-separated")
    rep.add_argument("--estimators", default="ls,auto", help="comma-separated")
    rep.add_argument("--noise", type=positive_float, default=None,
                     help="extra Gaussian measurement noise (m) on the recorded samples")
    rep.add_argument("--json", action="store_true", help="machine-readable output")
    rep.set_defaults(func=run_study)


def run_study(args) -> int:
    from ballcatch.estimation import ESTIMATORS
    from ballcatch.strategies import STRATEGIES, TIMINGS
    from ballcatch.study.recorded import replay_study
    from ballcatch.throws.recorded import RecordedFlights

    lists = {}
    for what, text, valid in (("strategy", args.strategies, STRATEGIES),
                              ("timing", args.timings, TIMINGS),
                              ("estimator", args.estimators, ESTIMATORS)):
        names = [s for s in text.split(",") if s]
        bad = [s for s in names if s not in valid]
        if not names or bad:
            raise UsageError(f"unknown {what} {bad or text!r}; valid: {', '.join(valid)}")
        lists[what] = names
    try:
        flights = RecordedFlights.load(args.throws)
        rows = replay_study(flights, [(s, t, e) for s in lists["strategy"]
                                      for t in lists["timing"] for e in lists["estimator"]],
                            noise=args.noise or 0.0)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.json:
        print_json([to_jsonable(r.__dict__) for r in rows])
        return 0
    print(f"{len(flights)} recorded flights from {args.throws}")
    for r in rows:
        print(f"  {r.strategy} ({r.timing}), {r.estimator}: caught {r.n_caught} of "
              f"{r.n_flights} (feasible {r.n_feasible}, {r.n_feasible_delayed} from the first "
              f"prediction); closest approach median {100 * r.median_distance:.1f} cm, "
              f"max {100 * r.max_distance:.1f} cm")
    return 0


def run_import(args) -> int:
    from ballcatch.io.flight_sources import read_track
    from ballcatch.io.flights import import_tracks

    out = writable_output(args.out)
    if args.skip_rows < 0:
        raise UsageError(f"--skip-rows must be >= 0, got {args.skip_rows}")
    try:
        tracks = [read_track(f, topic=args.topic, columns=args.columns,
                             time_scale=args.time_scale, skip_rows=args.skip_rows)
                  for f in args.files]
        flights, quality, reports = import_tracks(tracks, pool=args.gravity_pool)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.json:
        print_json({"files": [to_jsonable(r.__dict__) for r in reports],
                    "flights": [to_jsonable(q.__dict__) for q in quality], "out": str(out)})
    else:
        for r in reports:
            g = "" if r.gravity is None else (
                ", gravity (" + ", ".join(f"{x:.2f}" for x in r.gravity)
                + f") m/s² (spread {r.spread_deg:.1f} deg)")
            print(f"{r.source}: {r.n_samples} samples, {r.n_segments} segments, "
                  f"{r.n_flights} flights{g}")
        for q in quality:
            print("  " + q.line())
    if flights is None:
        raise UsageError("no flights found in the input; nothing written")
    flights.save(out)
    if not args.json:
        print(f"{len(flights)} flights -> {out}")
    return 0


def run(args) -> int:
    lo, hi = args.y_range
    try:  # the grid owns the rule (LO < HI, within MAX_LANDING_Y)
        ts = landing_grid((lo, hi))
    except ValueError as exc:
        raise UsageError(f"--y-range: {exc}") from None
    r = ts.ranges()
    r["y_range_m"] = [lo, hi]
    r["x_range_m"] = list(ts.meta["x_range"])
    r["grid"] = [ts.meta["nx"], ts.meta["ny"]]
    if args.json:
        print_json(r)
        return 0
    print(f"{r['count']} throws: {r['grid'][0]} x {r['grid'][1]} landing grid, "
          f"x in [{r['x_range_m'][0]:g}, {r['x_range_m'][1]:g}] m, y in [{lo:g}, {hi:g}] m, "
          "flight time 1 s")
    print(f"  phi   (heading)   [{r['phi_deg'][0]:7.3f}, {r['phi_deg'][1]:7.3f}] deg")
    print(f"  theta (elevation) [{r['theta_deg'][0]:7.3f}, {r['theta_deg'][1]:7.3f}] deg")
    print(f"  v0    (speed)     [{r['v0_m_s'][0]:7.3f}, {r['v0_m_s'][1]:7.3f}] m/s")
    return 0
