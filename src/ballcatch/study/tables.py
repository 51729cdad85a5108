"""Tables of a study: per-cell trial tables, the full trial table, the per-cell summary,
the feasibility table and the headline table.

Trial-table columns: the cell id and its factors (strategy, timing, rate Hz,
noise m, pose, limits, grid), the throw (throw_index, grid_ix, grid_iy,
landing_x/y m), the trial ``seed`` (uint64: re-run the trial alone with it),
the record (:data:`~ballcatch.study.execute.RECORD_COLUMNS`; times in s since
release, distances in m, null where a record has None), and the feasibility
bound of its (throw, pose, limits, drag): ``feasible``, ``feasible_time``
(earliest possible catch, s) and ``path_time`` (earliest time on the path, s),
then ``start_delay`` (s: when the cell's estimator can first predict, see
:func:`~ballcatch.study.conditions.start_delay`), ``feasible_delayed`` and
``feasible_delayed_time`` (the bound with the joints held until then).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from ballcatch.physics.columns import PHYSICS_COLUMNS
from ballcatch.sim import RECORD_COLUMNS, SimConfig
from ballcatch.study.conditions import (
    STUDY_ARM,
    cell_estimator,
    drag_of,
    grid_throws,
    limit_arm,
    pose_q,
    start_delay,
)
from ballcatch.study.design import FACTORS, GRID_THROWS, Cell, StudyDesign, valid_levels
from ballcatch.study.feasibility import feasibility
from ballcatch.study.information import informable_counts

#: Record columns summarised per cell (median and max) when present.
PEAK_COLUMNS = ("peak_joint_accel", "peak_joint_jerk")

#: Feasibility columns joined onto the trial table (the bound without a delay).
FEASIBILITY_COLUMNS = ("feasible", "feasible_time", "path_time")
#: ... and with the cell's perception delay.
DELAYED_COLUMNS = ("start_delay", "feasible_delayed", "feasible_delayed_time")

_STRING_FACTORS = ("strategy", "timing", "pose", "limits", "grid", "estimator", "motion", "drag",
                   "world")

#: Factors that make up a *series* in the report (what is compared); the rest are conditions.
SERIES_FACTORS = ("strategy", "timing", "estimator", "motion")
CONDITION_FACTORS = ("rate", "noise", "pose", "limits", "grid", "drag", "world")


def design_delays(design: StudyDesign) -> tuple[float, ...]:
    """Sorted distinct perception delays (s) of the design's cells, and 0."""
    return tuple(sorted({0.0} | {start_delay(cell_estimator(e, n, d), r)
                                 for e in design.level("estimator")
                                 for n in design.level("noise") for d in design.level("drag")
                                 for r in design.level("rate")}))


def _array(values: np.ndarray) -> pa.Array:
    """An Arrow array; non-finite floats become nulls (no NaN in outputs)."""
    values = np.asarray(values)
    if values.dtype == object:
        return pa.array(values.tolist(), type=pa.string())
    if values.dtype.kind == "f":
        return pa.array(values, mask=~np.isfinite(values), type=pa.float64())
    return pa.array(values)


def table_from_columns(columns: dict[str, np.ndarray]) -> pa.Table:
    return pa.table({k: _array(v) for k, v in columns.items()})


#: Columns of a cell's trial table (:func:`cell_table`), in order.
CELL_COLUMNS: tuple[str, ...] = ("cell_id", *FACTORS, "throw_index", "grid_ix", "grid_iy",
                                 "landing_x", "landing_y", *RECORD_COLUMNS, *PHYSICS_COLUMNS)


def cell_table(cell: Cell, columns: dict[str, np.ndarray]) -> pa.Table:
    """The trial table of one cell from :func:`~ballcatch.study.execute.run_group` columns."""
    idx = np.asarray(columns["throw_index"])
    n = idx.size
    throws = grid_throws(cell.grid)
    gi = throws.grid_index[idx]
    out: dict[str, np.ndarray] = {"cell_id": np.full(n, cell.cell_id, np.int64)}
    for f in FACTORS:
        val = getattr(cell, f)
        out[f] = np.full(n, val, dtype=object if f in _STRING_FACTORS else float)
    out.update({
        "throw_index": idx.astype(np.int32),
        "grid_ix": gi[:, 0].astype(np.int16), "grid_iy": gi[:, 1].astype(np.int16),
        "landing_x": throws.landing[idx, 0], "landing_y": throws.landing[idx, 1],
    })
    out.update({k: columns[k] for k in (*RECORD_COLUMNS, *PHYSICS_COLUMNS)})
    assert tuple(out) == CELL_COLUMNS, "cell_table must follow CELL_COLUMNS"
    return table_from_columns(out)


def feasibility_table(design: StudyDesign, config: SimConfig | None = None) -> pa.Table:
    """One row per (grid, pose, limits, drag, start_delay, throw) of the design: the bound.

    ``start_delay`` takes 0 and every delay of the design's (estimator, rate) pairs.
    ``config`` (optional) supplies capture radius, step, gravity and ``t_max``; its
    drag is replaced by each drag level's.
    """
    base = config or SimConfig(arm=STUDY_ARM)
    idx = design.throw_indices
    delays = design_delays(design)
    combos = [(p, lim, d) for p in design.level("pose") for lim in design.level("limits")
              for d in delays]
    q0 = np.stack([pose_q(p) for p, _, _ in combos])
    speed = np.stack([limit_arm(lim).max_speed for _, lim, _ in combos])
    accels = [limit_arm(lim).max_accel for _, lim, _ in combos]
    accel = None if all(a is None for a in accels) else np.stack(
        [a if a is not None else np.full(3, np.inf) for a in accels])
    delay = np.array([d for _, _, d in combos])
    parts = []
    for grid in design.level("grid"):
        throws = grid_throws(grid)
        for drag in design.level("drag"):
            cfg = replace(base, drag=drag_of(drag))
            f = feasibility(STUDY_ARM, throws.p0[idx], throws.v[idx], q0, speed, accel,
                            config=cfg, start_delay=delay)
            for c, (pose, lim, d) in enumerate(combos):
                n = idx.size
                parts.append(table_from_columns({
                    "grid": np.full(n, grid, dtype=object), "pose": np.full(n, pose, dtype=object),
                    "limits": np.full(n, lim, dtype=object), "drag": np.full(n, drag, dtype=object),
                    "start_delay": np.full(n, d), "throw_index": idx.astype(np.int32),
                    "landing_x": throws.landing[idx, 0], "landing_y": throws.landing[idx, 1],
                    "feasible": f.feasible[:, c], "feasible_time": f.earliest_time[:, c],
                    "path_time": f.path_time[:, c], "ball_end_time": f.end_time,
                }))
    return pa.concat_tables(parts)


def _codes(column, levels: tuple) -> np.ndarray:
    return pc.index_in(column, value_set=pa.array(list(levels))).to_numpy(zero_copy_only=False)


def _feasibility_keys(table: pa.Table, delay_ms: np.ndarray) -> np.ndarray:
    """An integer key per row from (grid, pose, limits, drag, delay in ms, throw_index)."""
    valid = valid_levels()
    key = np.zeros(table.num_rows, dtype=np.int64)
    for name in ("grid", "pose", "limits", "drag"):
        key = key * len(valid[name]) + _codes(table[name], valid[name])
    key = key * 100_000 + delay_ms
    return key * GRID_THROWS + table["throw_index"].to_numpy(zero_copy_only=False)


def _ms(seconds: np.ndarray) -> np.ndarray:
    return np.round(np.asarray(seconds, dtype=float) * 1000.0).astype(np.int64)


def trial_delays(trials: pa.Table) -> np.ndarray:
    """``(N,)`` s: each trial's perception delay, from the estimator it ran
    (:func:`~ballcatch.study.conditions.cell_estimator`) and its rate."""
    cols = [trials[f].to_numpy(zero_copy_only=False) for f in ("estimator", "noise", "drag",
                                                               "rate")]
    out = np.zeros(trials.num_rows)
    keys = {(str(e), float(n), str(d), float(r)) for e, n, d, r in zip(*cols, strict=True)}
    for e, n, d, r in keys:
        sel = (cols[0] == e) & (cols[1] == n) & (cols[2] == d) & (cols[3] == r)
        out[sel] = start_delay(cell_estimator(e, n, d), r)
    return out


def assemble_trials(cell_tables: list[pa.Table], feas: pa.Table) -> pa.Table:
    """Concatenate cell tables (in the order given: the design's) and join the feasibility
    columns: the bound without delay, and with each trial's perception delay."""
    trials = pa.concat_tables(cell_tables)
    fkey = _feasibility_keys(feas, _ms(_np(feas, "start_delay")))
    lookup = {int(k): i for i, k in enumerate(fkey)}

    def take_for(delay_ms: np.ndarray) -> pa.Array:
        keys = _feasibility_keys(trials, delay_ms)
        take = np.array([lookup.get(int(k), -1) for k in keys], dtype=np.int64)
        if np.any(take < 0):
            raise ValueError("feasibility table lacks rows for some trials")
        return pa.array(take)

    now = take_for(np.zeros(trials.num_rows, dtype=np.int64))
    for name in FEASIBILITY_COLUMNS:
        trials = trials.append_column(name, feas[name].take(now))
    delays = trial_delays(trials)
    later = take_for(_ms(delays))
    trials = trials.append_column("start_delay", pa.array(delays, type=pa.float64()))
    trials = trials.append_column("feasible_delayed", feas["feasible"].take(later))
    trials = trials.append_column("feasible_delayed_time", feas["feasible_time"].take(later))
    return trials


def _np(table: pa.Table, name: str) -> np.ndarray:
    """A column as numpy (float nulls become NaN)."""
    return table[name].to_numpy(zero_copy_only=False)


def _cell_major_order(cid: np.ndarray) -> np.ndarray:
    """Row order grouping the rows of each cell, cells in order of first appearance."""
    _, first, inv = np.unique(cid, return_index=True, return_inverse=True)
    rank = np.argsort(np.argsort(first))
    return np.argsort(rank[inv.ravel()], kind="stable")


def summary_table(trials: pa.Table) -> pa.Table:
    """Per cell: trials, caught, feasible, efficiency = caught / feasible, and distances.

    ``feasible_delayed``: throws feasible with the joints held until the cell's
    estimator can first predict (``start_delay`` s). ``within_10cm``: not caught
    but the closest approach was under 0.1 m (the maps' blue).
    ``caught_infeasible``: catches on throws the bound calls infeasible (0 unless
    the bound is broken); ``caught_infeasible_delayed`` the same for the delayed
    bound. Peak joint acceleration (rad/s²) and jerk (rad/s³): median and max
    over the cell's trials (where the record has them). ``informable``: the information
    bound summed over the cell's throws (:mod:`~ballcatch.study.information`; an
    expected count, <= ``feasible_delayed``).
    """
    order = _cell_major_order(_np(trials, "cell_id"))
    cid = _np(trials, "cell_id")[order]
    starts = np.flatnonzero(np.r_[True, cid[1:] != cid[:-1]])
    ends = np.r_[starts[1:], cid.size]
    caught = _np(trials, "caught")[order].astype(bool)
    caught_f = _np(trials, "caught_frame")[order].astype(bool)
    feas = _np(trials, "feasible")[order].astype(bool)
    feas_d = _np(trials, "feasible_delayed")[order].astype(bool)
    delay = _np(trials, "start_delay")[order]
    dmin = _np(trials, "min_distance")[order]
    tcatch = _np(trials, "catch_time")[order]
    actions = _np(trials, "action_count")[order].astype(float)
    peaks = {name: _np(trials, name)[order].astype(float) for name in PEAK_COLUMNS
             if name in trials.column_names}
    rows: dict[str, list] = {k: [] for k in (
        "cell_id", *FACTORS, "trials", "caught", "feasible", "feasible_delayed", "start_delay",
        "efficiency", "caught_frame", "within_10cm", "caught_infeasible",
        "caught_infeasible_delayed", "median_min_distance", "mean_min_distance",
        "median_catch_time", "mean_action_count",
        *(f"{stat}_{name}" for name in peaks for stat in ("median", "max")))}
    factor_cols = {f: trials[f].take(pa.array(order[starts])).to_pylist() for f in FACTORS}
    for j, (a, b) in enumerate(zip(starts, ends, strict=True)):
        c, f, d = caught[a:b], feas[a:b], dmin[a:b]
        rows["cell_id"].append(int(cid[a]))
        for name in FACTORS:
            rows[name].append(factor_cols[name][j])
        rows["trials"].append(b - a)
        rows["caught"].append(int(c.sum()))
        rows["feasible"].append(int(f.sum()))
        rows["feasible_delayed"].append(int(feas_d[a:b].sum()))
        rows["start_delay"].append(float(delay[a]))
        rows["efficiency"].append(float(c.sum() / f.sum()) if f.sum() else float("nan"))
        rows["caught_frame"].append(int(caught_f[a:b].sum()))
        rows["within_10cm"].append(int((~c & (d < 0.1)).sum()))
        rows["caught_infeasible"].append(int((c & ~f).sum()))
        rows["caught_infeasible_delayed"].append(int((c & ~feas_d[a:b]).sum()))
        rows["median_min_distance"].append(float(np.median(d)))
        rows["mean_min_distance"].append(float(np.mean(d)))
        tc = tcatch[a:b][c]
        rows["median_catch_time"].append(float(np.median(tc)) if tc.size else float("nan"))
        rows["mean_action_count"].append(float(np.mean(actions[a:b])))
        for name, vals in peaks.items():
            v = vals[a:b][np.isfinite(vals[a:b])]
            rows[f"median_{name}"].append(float(np.median(v)) if v.size else float("nan"))
            rows[f"max_{name}"].append(float(np.max(v)) if v.size else float("nan"))
    tix = _np(trials, "throw_index")[order]
    rows["informable"] = list(informable_counts(
        [{f: rows[f][j] for f in ("grid", "pose", "limits", "drag", "rate", "noise",
                                  "start_delay")} for j in range(len(starts))],
        [tix[a:b] for a, b in zip(starts, ends, strict=True)]))
    cols = {}
    for k, v in rows.items():
        if k in _STRING_FACTORS:
            cols[k] = np.array(v, dtype=object)
        elif k in ("rate", "noise", "start_delay", "informable") or k.startswith(
                ("median", "mean", "max", "efficiency")):
            cols[k] = np.array(v, dtype=float)
        else:
            cols[k] = np.array(v, dtype=np.int64)
    return table_from_columns(cols)


#: The headline condition: standard pose, centred grid; noise levels and rates shown.
HEADLINE_NOISE = (0.0, 0.01, 0.025)
HEADLINE_RATES = (30.0, 120.0)


def series_of(row: dict) -> tuple:
    """The series key (:data:`SERIES_FACTORS` levels) of a summary or trial row."""
    return tuple(row[f] for f in SERIES_FACTORS)


def series_list(rows: list[dict]) -> list[tuple]:
    """Distinct series of ``rows``, in first-seen (cell-id) order."""
    out: list[tuple] = []
    for r in rows:
        k = series_of(r)
        if k not in out:
            out.append(k)
    return out


def series_label(key: tuple, varying: tuple[str, ...] | None = None) -> str:
    """``closest-point/at-once/kf``: the series' levels, only of the ``varying`` factors
    (None: all of them; an empty selection shows the strategy and timing)."""
    shown = [f for f in SERIES_FACTORS if varying is None or f in varying]
    if not shown:
        shown = ["strategy", "timing"]
    lv = dict(zip(SERIES_FACTORS, key, strict=True))
    return "/".join(str(lv[f]) for f in shown)


def varying_series_factors(rows: list[dict]) -> tuple[str, ...]:
    """Series factors with more than one level among ``rows`` (none varying: the strategy)."""
    vary = tuple(f for f in SERIES_FACTORS if len({r[f] for r in rows}) > 1)
    return vary or ("strategy",)


def headline(summary: pa.Table, limits: str = "cyton", pose: str = "standard",
             grid: str = "centred", drag: str = "none") -> dict:
    """Caught / feasible / feasible-with-delay / total per series x (rate, noise) for one
    condition.

    Returns ``{"condition": {...}, "columns": [(rate, noise), ...], "rows":
    [{"series": key, "strategy", "timing", "estimator", "motion",
    "cells": [(caught, feasible, feasible_delayed, total) | None, ...]}]}``.
    """
    s = summary.to_pylist()
    sel = [r for r in s if r["limits"] == limits and r["pose"] == pose and r["grid"] == grid
           and r["drag"] == drag]
    columns = [(rate, noise) for rate in HEADLINE_RATES for noise in HEADLINE_NOISE]
    rows = []
    for key in series_list(sel):
        cells = []
        for rate, noise in columns:
            hit = [r for r in sel if series_of(r) == key and r["rate"] == rate
                   and r["noise"] == noise]
            cells.append((hit[0]["caught"], hit[0]["feasible"], hit[0]["feasible_delayed"],
                          hit[0]["trials"]) if hit else None)
        rows.append({"series": key, **dict(zip(SERIES_FACTORS, key, strict=True)),
                     "cells": cells})
    return {"condition": {"limits": limits, "pose": pose, "grid": grid, "drag": drag},
            "columns": columns, "rows": rows}


def _rank(rows: list[dict]) -> list[dict]:
    """Series totals over ``rows``, ranked by caught (ties: by caught / feasible)."""
    out = []
    for key in series_list(rows):
        mine = [r for r in rows if series_of(r) == key]
        caught = sum(r["caught"] for r in mine)
        feas = sum(r["feasible"] for r in mine)
        out.append({"series": key, "caught": caught, "feasible": feas,
                    "feasible_delayed": sum(r["feasible_delayed"] for r in mine),
                    "informable": sum(r.get("informable", float("nan")) for r in mine),
                    "trials": sum(r["trials"] for r in mine),
                    "efficiency": caught / feas if feas else None})
    out.sort(key=lambda e: (-e["caught"], -(e["efficiency"] or 0.0)))
    for i, e in enumerate(out):
        e["rank"] = 1 + sum(o["caught"] > e["caught"] for o in out[:i])
    return out


def ranking(summary: pa.Table) -> dict:
    """The series ranked by total caught, overall and per (drag, noise, rate).

    Returns ``{"overall": [entry, ...], "conditions": [((drag, noise, rate), [entry, ...])]}``
    with entries ``{"rank", "series", "caught", "feasible", "feasible_delayed", "informable",
    "trials", "efficiency"}`` (sums over the summary's cells; efficiency = caught / feasible).
    """
    rows = summary.to_pylist()
    conds = sorted({(r["drag"], r["noise"], r["rate"]) for r in rows},
                   key=lambda k: (k[0] != "none", k[0], k[1], k[2]))
    return {"overall": _rank(rows),
            "conditions": [(k, _rank([r for r in rows if (r["drag"], r["noise"], r["rate"]) == k]))
                           for k in conds]}


def motion_table(trials: pa.Table) -> list[dict]:
    """Per series: caught, feasible, and the peak joint acceleration (rad/s²) and jerk
    (rad/s³) over its trials (median and max; None where the record lacks them)."""
    cols = {f: trials[f].to_pylist() for f in SERIES_FACTORS}
    keys = list(zip(*(cols[f] for f in SERIES_FACTORS), strict=True))
    caught = _np(trials, "caught").astype(bool)
    feas = _np(trials, "feasible").astype(bool)
    peaks = {n: _np(trials, n).astype(float) for n in PEAK_COLUMNS if n in trials.column_names}
    index: dict[tuple, list[int]] = {}
    for i, k in enumerate(keys):
        index.setdefault(k, []).append(i)
    out = []
    for k, ii in index.items():
        ii = np.array(ii)
        e = {"series": k, "trials": int(ii.size), "caught": int(caught[ii].sum()),
             "feasible": int(feas[ii].sum())}
        for n in PEAK_COLUMNS:
            v = peaks[n][ii] if n in peaks else np.array([])
            v = v[np.isfinite(v)]
            e[f"median_{n}"] = float(np.median(v)) if v.size else None
            e[f"max_{n}"] = float(np.max(v)) if v.size else None
        out.append(e)
    return out
