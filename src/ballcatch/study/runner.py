"""Run a study end to end: check the output folder, simulate the missing cells (saving
each as it completes), assemble the tables, compute the feasibility bound, write the report.
"""

from __future__ import annotations

import csv
import io
import time
from dataclasses import dataclass, field
from pathlib import Path

import pyarrow as pa

from ballcatch import __version__
from ballcatch.robot import RELAXED_SPEED_FACTOR
from ballcatch.sim import CAPTURE_RADIUS
from ballcatch.study import store
from ballcatch.study.conditions import config_hash
from ballcatch.study.cost import task_ms
from ballcatch.study.design import Cell, StudyDesign, condition_levels
from ballcatch.study.engines import Engine, make_engine
from ballcatch.study.execute import make_tasks
from ballcatch.study.progress import Progress, Silent
from ballcatch.study.tables import (
    CELL_COLUMNS,
    assemble_trials,
    cell_table,
    feasibility_table,
    summary_table,
)


@dataclass(frozen=True)
class StudyOutputs:
    """Where a finished study's files are, and what the run did (times in s)."""

    out: Path
    report: Path | None
    trials: Path
    summary: Path
    feasibility: Path
    manifest: Path
    cells_run: int
    cells_reused: int
    timings: dict = field(default_factory=dict)


def _csv_bytes(table: pa.Table) -> bytes:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(table.column_names)
    for row in zip(*(table[c].to_pylist() for c in table.column_names), strict=True):
        w.writerow(["" if v is None else (f"{v:.10g}" if isinstance(v, float) else v) for v in row])
    return buf.getvalue().encode("utf-8")


def _identity(cell: Cell, design: StudyDesign) -> dict:
    """What a saved cell file must carry to be reused: id, config hash, seed, the condition
    its noise seeds derive from (cells saved when seeds hashed every level are recomputed),
    throws, and
    the trial-table columns it was written with (a cell saved before a column existed —
    e.g. the world factor and the physics columns — is recomputed, not mixed in)."""
    return {"cell_id": cell.cell_id, "config_hash": config_hash(cell, design.throw_indices),
            "seed": design.seed, "seed_from": condition_levels(cell.levels()),
            "throws": design.to_json()["throws"], "columns": list(CELL_COLUMNS)}


def _reusable(out: Path, cells: list[Cell], design: StudyDesign, progress: Progress
              ) -> set[int]:
    """Ids of saved cells whose stored identity equals the requested one; the others are
    recomputed (and the run says how many, and why)."""
    saved = store.finished_cells(out)
    n_throws = len(design.throw_indices)
    done, stale = set(), 0
    for c in cells:
        if c.cell_id not in saved:
            continue
        ident, rows = store.cell_identity(out, c.cell_id)
        if ident == _identity(c, design) and rows == n_throws:
            done.add(c.cell_id)
        else:
            stale += 1
    if stale:
        progress.log(f"recomputing {stale} saved cells whose configuration, seed or throws "
                     "differ from this run's")
    return done


def run_study(
    design: StudyDesign,
    out: str | Path,
    *,
    engine: str | Engine = "local",
    address: str | None = None,
    workers: int = 2,
    resume: bool = False,
    progress: Progress | bool | None = None,
    report: bool = True,
    max_trials_per_call: int | None = None,
) -> StudyOutputs:
    """Run ``design`` into folder ``out`` and return where everything went.

    ``resume``: keep the finished cells saved in ``out/cells`` (same seed and
    throws required) and run only the missing ones; otherwise a previous run's
    cells are discarded. Raises :class:`~ballcatch.study.store.OutputError` or
    ValueError before any computation when the folder or the engine is unusable.
    ``progress``: a :class:`~ballcatch.study.progress.Progress` (default: a bar with a
    rate-based ETA on stderr), or False for none.
    """
    if progress is None or progress is True:
        progress = Progress()
    elif progress is False:
        progress = Silent()
    t_start = time.perf_counter()
    out = store.prepare_output(out, design.n_trials)
    lock = store.FolderLock(out).acquire()
    try:
        return _run_locked(design, out, engine, address, workers, resume, progress, report,
                           max_trials_per_call, t_start)
    finally:
        lock.release()


def _run_locked(design, out, engine, address, workers, resume, progress, report,
                max_trials_per_call, t_start) -> StudyOutputs:
    eng = make_engine(engine, address=address, workers=workers) if isinstance(engine, str) \
        else engine
    store.remove_stale_temp_files(out)
    if not resume:
        n_old = store.discard_cells(out)
        store.remove_outputs(out)
        if n_old:
            progress.log(f"discarded {n_old} cells of a previous run in {out} "
                         "(use --resume to keep them)")
    cells = design.cells()
    n_throws = len(design.throw_indices)
    by_id: dict[int, Cell] = {c.cell_id: c for c in cells}
    done = _reusable(out, cells, design, progress) if resume else set()
    todo = [c for c in cells if c.cell_id not in done]
    manifest = {"ballcatch_version": __version__, "design": design.to_json(),
                "status": "running", "cells_total": len(cells)}
    store.write_manifest(out, manifest)
    if done:
        progress.log(f"resuming: {len(done)} of {len(cells)} cells already done")
    tasks = make_tasks(todo, design.seed, design.throws, max_trials_per_call)
    progress.start(len(cells), design.n_trials, len(done), len(done) * n_throws,
                   total_work=sum(task_ms(t) for t in tasks), done_work=0.0)

    fresh: dict[int, pa.Table] = {}  # cells run now: no need to read them back

    def on_done(task, results) -> None:
        for cid, cols in results:
            fresh[cid] = cell_table(by_id[cid], cols)
            store.write_cell(out, cid, fresh[cid], _identity(by_id[cid], design))
        progress.advance(len(results), len(results) * n_throws, work=task_ms(task))

    try:
        t_sim = time.perf_counter()
        eng.run(tasks, on_done)
        progress.finish()
        t_sim = time.perf_counter() - t_sim
        progress.phase("feasibility bound and tables")
        tables, paths, timings = _write_tables(out, design, [
            fresh[c.cell_id] if c.cell_id in fresh else store.read_cell(out, c.cell_id)
            for c in cells])
        timings = {"simulate_s": t_sim, **timings}
        t_rep = time.perf_counter()
        report_path = None
        if report:
            text = f"Simulated {len(todo)} cells in {t_sim:.1f} s ({len(done)} reused) " \
                   f"with the {eng.name} engine."
            progress.phase("report: replays and figures")
            report_path, timings["replay_mismatches"] = _write_report(
                out, design, tables, text, getattr(eng, "map", None))
    finally:
        progress.close()
        close = getattr(eng, "close", None)  # the run owns the engine (worker pool)
        if close is not None:
            close()
    timings["report_s"] = time.perf_counter() - t_rep
    timings["total_s"] = time.perf_counter() - t_start
    manifest.update(status="complete", cells_run=len(todo), cells_reused=len(done),
                    engine=eng.name, timings=timings)
    manifest_path = store.write_manifest(out, manifest)
    return StudyOutputs(out=out, report=report_path, trials=paths["trials.parquet"],
                        summary=paths["summary.parquet"], feasibility=paths["feasibility.parquet"],
                        manifest=manifest_path, cells_run=len(todo), cells_reused=len(done),
                        timings=timings)


def _write_tables(out: Path, design: StudyDesign, cell_tables: list[pa.Table]
                  ) -> tuple[dict[str, pa.Table], dict[str, Path], dict[str, float]]:
    """Feasibility, the trial and summary tables: computed and written atomically."""
    t0 = time.perf_counter()
    feas = feasibility_table(design)
    t_feas = time.perf_counter() - t0
    trials = assemble_trials(cell_tables, feas)
    summary = summary_table(trials)
    paths = {name: out / name for name in ("trials.parquet", "summary.parquet", "summary.csv",
                                          "feasibility.parquet")}
    store.write_parquet(paths["trials.parquet"], trials)
    store.write_parquet(paths["summary.parquet"], summary)
    store.atomic_write_bytes(paths["summary.csv"], _csv_bytes(summary))
    store.write_parquet(paths["feasibility.parquet"], feas)
    tables = {"trials": trials, "summary": summary, "feasibility": feas}
    return tables, paths, {"feasibility_s": t_feas, "assemble_s": time.perf_counter() - t0}


def _write_report(out: Path, design: StudyDesign, tables: dict[str, pa.Table], timing_text: str,
                  mapper) -> tuple[Path, int]:
    """``report.html`` (atomically); returns its path and the replay mismatches."""
    from ballcatch.study.replay import replay_payload, select_trials
    from ballcatch.study.report import build_report

    replay = replay_payload(select_trials(tables["trials"]))
    info = {"capture_radius": CAPTURE_RADIUS, "relaxed_factor": RELAXED_SPEED_FACTOR,
            "timing_text": timing_text}
    text = build_report(design, tables["summary"], tables["trials"], tables["feasibility"],
                        replay, info, mapper=mapper)
    path = store.atomic_write_text(out / "report.html", text)
    return path, sum(not t["matches_table"] for t in replay["trials"])
