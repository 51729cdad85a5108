"""``ballcatch study``: the factorial study of SPEC §9, its tables, figures and report."""

from __future__ import annotations

import argparse
import sys

from ballcatch.cli.common import UsageError, nonnegative_int
from ballcatch.study.design import (
    FACTORS,
    GRID_THROWS,
    PRESETS,
    StudyDesign,
    parse_factors,
)
from ballcatch.study.engines import ENGINES, make_engine
from ballcatch.study.progress import Progress
from ballcatch.study.store import OutputError, finished_cells, prepare_output


def _positive_int(text: str) -> int:
    value = nonnegative_int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1: {text!r}")
    return value


def register(sub) -> None:
    p = sub.add_parser(
        "study", help="run the catching study (strategies x noise x rate x pose x limits x grid x "
        "estimator x motion x drag x world)",
        description="Simulate the full factorial of SPEC §9 (320 cells x 315 throws = 100,800 "
        "trials by default) and write every trial, a summary per cell, the feasibility bound, "
        "figures and a self-contained report.html into --out. Finished cells are saved as they "
        "complete; --resume finishes an interrupted run.")
    p.add_argument("--out", default="study-out", metavar="DIR",
                   help="output folder (created; default: study-out)")
    p.add_argument("--factors", nargs="+", default=[], metavar="FACTOR=V1,V2",
                   help="restrict factors, e.g. noise=0,0.01 rate=30 strategy=closest-point; "
                        f"factors: {', '.join(FACTORS)}")
    p.add_argument("--preset", default=None, metavar="NAME",
                   help=f"starting levels: {', '.join(PRESETS)} (default: default). quick: "
                        "noise 0 and 0.025 m, standard pose, Cyton limits, centred grid (16 "
                        "cells); compare: fixed-height, closest-point, time-aware, uncertain x "
                        "wait, at-once x estimators ls, kf, by-condition x drag none, tennis "
                        "(288 cells); control: "
                        "closest-point, time-aware at once x motions velocity, trapezoid, "
                        "ruckig (24 cells); source: the source study's setup (Cyton limits, "
                        "centred grid, 80 cells) with its findings beside ours (frame-instant "
                        "rule, bounded-noise re-run, prospective numbers). --factors overrides "
                        "them")
    p.add_argument("--quick", action="store_true", help="alias for --preset quick")
    p.add_argument("--engine", default="local", metavar="ENGINE",
                   help=f"where to run: {', '.join(ENGINES)} (default local)")
    p.add_argument("--address", default=None, metavar="ADDR",
                   help="Ray cluster address for --engine ray (default: start a local one)")
    p.add_argument("--workers", type=_positive_int, default=2,
                   help="worker processes (local) or CPUs of a new local Ray instance (default 2)")
    p.add_argument("--resume", action="store_true",
                   help="keep the cells finished in DIR/cells and run only the missing ones")
    p.add_argument("--seed", type=nonnegative_int, default=0, metavar="N",
                   help="study seed (default 0); trial seeds derive from it, cell and throw")
    p.add_argument("--throw-stride", type=_positive_int, default=1, metavar="K",
                   help="use every K-th throw of the 315-throw grid (default 1: all)")
    p.add_argument("--no-report", action="store_true", help="write the tables only")
    p.add_argument("--mcap-trials", type=_positive_int, default=None, metavar="N",
                   help="also write N trials (the report's replays first) as Foxglove-ready "
                   "MCAP files into DIR/mcap/ (needs the mcap package)")
    p.set_defaults(func=run)


def design_from_args(args) -> StudyDesign:
    preset = getattr(args, "preset", None)
    if args.quick and preset not in (None, "quick"):
        raise UsageError(f"--quick is --preset quick; it conflicts with --preset {preset}")
    preset = "quick" if args.quick else (preset or "default")
    if preset not in PRESETS:
        raise UsageError(f"unknown preset {preset!r}; valid: {', '.join(PRESETS)}")
    base = PRESETS[preset]
    try:
        levels = parse_factors(args.factors, base)
        throws = None if args.throw_stride == 1 else tuple(range(0, GRID_THROWS, args.throw_stride))
        return StudyDesign(levels=tuple(levels.items()), seed=args.seed, throws=throws,
                           meta={"preset": preset})
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def run(args) -> int:
    from ballcatch.study.runner import run_study

    design = design_from_args(args)
    if args.mcap_trials:
        from ballcatch.study.share import MAX_MCAP_TRIALS

        if args.mcap_trials > MAX_MCAP_TRIALS:
            raise UsageError(f"--mcap-trials must be 1..{MAX_MCAP_TRIALS}, "
                             f"got {args.mcap_trials}")
        try:
            import mcap  # noqa: F401
        except ImportError:
            raise UsageError("--mcap-trials needs the mcap package: python3 -m pip install "
                             "mcap (the extra ballcatch[share])") from None
    if args.engine not in ENGINES:
        raise UsageError(f"unknown engine {args.engine!r}; valid: {', '.join(ENGINES)}")
    if args.address and args.engine != "ray":
        raise UsageError("--address is only for --engine ray")
    try:  # before any computation: the folder must be usable and the engine available
        prepare_output(args.out, design.n_trials)
        engine = make_engine(args.engine, address=args.address, workers=args.workers)
    except ValueError as exc:  # OutputError, or Ray missing
        raise UsageError(str(exc)) from None
    progress = Progress()
    progress.log(f"{design.n_cells} cells x {len(design.throw_indices)} throws = "
                 f"{design.n_trials:,} trials -> {args.out}")
    try:
        res = run_study(design, args.out, engine=engine, address=args.address,
                        workers=args.workers, resume=args.resume, progress=progress,
                        report=not args.no_report)
    except OutputError as exc:
        raise UsageError(str(exc)) from None
    except KeyboardInterrupt:
        progress.finish()
        n = len(finished_cells(args.out))
        print(f"ballcatch study: interrupted; {n} finished cells are saved in "
              f"{args.out}/cells: run again with --resume to finish", file=sys.stderr)
        return 130
    except ValueError as exc:  # engine problems (Ray missing or unreachable)
        raise UsageError(str(exc)) from None
    t = res.timings
    progress.log(f"done in {t['total_s']:.1f} s (simulation {t['simulate_s']:.1f} s, "
                 f"{res.cells_run} cells run, {res.cells_reused} reused)")
    print(f"trials:  {res.trials}")
    print(f"summary: {res.summary.with_suffix('.csv')}")
    if res.report is not None:
        print(f"report:  {res.report}")
    if args.mcap_trials:
        from ballcatch.study.share import export_mcap_trials

        try:
            files = export_mcap_trials(args.out, args.mcap_trials)
        except (ValueError, ImportError) as exc:
            raise UsageError(str(exc)) from None
        from ballcatch.io.foxglove import layout_path

        print(f"mcap:    {len(files)} trials in {args.out}/mcap/ (layout: {layout_path()})")
    return 0
