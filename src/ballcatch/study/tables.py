"""Tables of a study: per-cell trial tables, the full trial table, the per-cell summary,
the feasibility table and the headline table.

Trial-table columns: the cell id and its factors (strategy, timing, rate Hz,
noise m, pose, limits, grid), the throw (throw_index, grid_ix, grid_iy,
landing_x/y m), the trial ``seed`` (uint64: re-run the trial alone with it),
the record (:data:`~ballcatch.study.execute.RECORD_COLUMNS`; times in s since
release, distances in m, null where a record has None), and the feasibility
bound of its (throw, pose, limits): ``feasible``, ``feasible_time`` (earliest
possible catch, s) and ``path_time`` (earliest time on the path, s).
"""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from ballcatch.sim import SimConfig
from ballcatch.study.conditions import STUDY_ARM, grid_throws, limit_arm, pose_q
from ballcatch.study.design import FACTORS, GRID_THROWS, Cell, StudyDesign, valid_levels
from ballcatch.study.execute import RECORD_COLUMNS
from ballcatch.study.feasibility import feasibility

#: Feasibility columns joined onto the trial table.
FEASIBILITY_COLUMNS = ("feasible", "feasible_time", "path_time")

_STRING_FACTORS = ("strategy", "timing", "pose", "limits", "grid")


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


def cell_table(cell: Cell, columns: dict[str, np.ndarray]) -> pa.Table:
    """The trial table of one cell from :func:`~ballcatch.study.execute.run_group` columns."""
    idx = np.asarray(columns["throw_index"])
    n = idx.size
    throws = grid_throws(cell.grid)
    gi = throws.grid_index[idx]
    out: dict[str, np.ndarray] = {"cell_id": np.full(n, cell.cell_id, np.int32)}
    for f in FACTORS:
        val = getattr(cell, f)
        out[f] = np.full(n, val, dtype=object if f in _STRING_FACTORS else float)
    out.update({
        "throw_index": idx.astype(np.int32),
        "grid_ix": gi[:, 0].astype(np.int16), "grid_iy": gi[:, 1].astype(np.int16),
        "landing_x": throws.landing[idx, 0], "landing_y": throws.landing[idx, 1],
        "seed": np.asarray(columns["seed"], dtype=np.uint64),
    })
    out.update({k: columns[k] for k in RECORD_COLUMNS})
    return table_from_columns(out)


def feasibility_table(design: StudyDesign, config: SimConfig | None = None) -> pa.Table:
    """One row per (grid, pose, limits, throw) of the design: the feasibility bound."""
    idx = design.throw_indices
    poses, limits = design.level("pose"), design.level("limits")
    combos = [(p, lim) for p in poses for lim in limits]
    q0 = np.stack([pose_q(p) for p, _ in combos])
    speed = np.stack([limit_arm(lim).max_speed for _, lim in combos])
    accels = [limit_arm(lim).max_accel for _, lim in combos]
    accel = None if all(a is None for a in accels) else np.stack(
        [a if a is not None else np.full(3, np.inf) for a in accels])
    parts = []
    for grid in design.level("grid"):
        throws = grid_throws(grid)
        f = feasibility(STUDY_ARM, throws.p0[idx], throws.v[idx], q0, speed, accel,
                        config=config)
        for c, (pose, lim) in enumerate(combos):
            n = idx.size
            parts.append(table_from_columns({
                "grid": np.full(n, grid, dtype=object), "pose": np.full(n, pose, dtype=object),
                "limits": np.full(n, lim, dtype=object), "throw_index": idx.astype(np.int32),
                "landing_x": throws.landing[idx, 0], "landing_y": throws.landing[idx, 1],
                "feasible": f.feasible[:, c], "feasible_time": f.earliest_time[:, c],
                "path_time": f.path_time[:, c], "ball_end_time": f.end_time,
            }))
    return pa.concat_tables(parts)


def _codes(column, levels: tuple) -> np.ndarray:
    return pc.index_in(column, value_set=pa.array(list(levels))).to_numpy(zero_copy_only=False)


def _feasibility_keys(table: pa.Table) -> np.ndarray:
    """An integer key per row from (grid, pose, limits, throw_index)."""
    valid = valid_levels()
    key = np.zeros(table.num_rows, dtype=np.int64)
    for name in ("grid", "pose", "limits"):
        key = key * len(valid[name]) + _codes(table[name], valid[name])
    return key * GRID_THROWS + table["throw_index"].to_numpy(zero_copy_only=False)


def assemble_trials(cell_tables: list[pa.Table], feas: pa.Table) -> pa.Table:
    """Concatenate cell tables (sorted by cell id, throw) and join the feasibility columns."""
    trials = pa.concat_tables(sorted(cell_tables, key=lambda t: t["cell_id"][0].as_py()))
    fkey = _feasibility_keys(feas)
    lookup = np.full(int(fkey.max()) + 1 if fkey.size else 1, -1, dtype=np.int64)
    lookup[fkey] = np.arange(fkey.size)
    take = lookup[_feasibility_keys(trials)]
    if np.any(take < 0):
        raise ValueError("feasibility table lacks rows for some trials")
    for name in FEASIBILITY_COLUMNS:
        trials = trials.append_column(name, feas[name].take(pa.array(take)))
    return trials


def _np(table: pa.Table, name: str) -> np.ndarray:
    """A column as numpy (float nulls become NaN)."""
    return table[name].to_numpy(zero_copy_only=False)


def summary_table(trials: pa.Table) -> pa.Table:
    """Per cell: trials, caught, feasible, efficiency = caught / feasible, and distances.

    ``within_10cm``: not caught but the closest approach was under 0.1 m (the
    maps' blue). ``caught_infeasible``: catches on throws the bound calls
    infeasible (0 unless the bound is broken).
    """
    cid = _np(trials, "cell_id")
    order = np.argsort(cid, kind="stable")
    cid = cid[order]
    starts = np.flatnonzero(np.r_[True, cid[1:] != cid[:-1]])
    ends = np.r_[starts[1:], cid.size]
    caught = _np(trials, "caught")[order].astype(bool)
    caught_f = _np(trials, "caught_frame")[order].astype(bool)
    feas = _np(trials, "feasible")[order].astype(bool)
    dmin = _np(trials, "min_distance")[order]
    tcatch = _np(trials, "catch_time")[order]
    actions = _np(trials, "action_count")[order].astype(float)
    rows: dict[str, list] = {k: [] for k in (
        "cell_id", *FACTORS, "trials", "caught", "feasible", "efficiency", "caught_frame",
        "within_10cm", "caught_infeasible", "median_min_distance", "mean_min_distance",
        "median_catch_time", "mean_action_count")}
    factor_cols = {f: trials[f].take(pa.array(order[starts])).to_pylist() for f in FACTORS}
    for j, (a, b) in enumerate(zip(starts, ends, strict=True)):
        c, f, d = caught[a:b], feas[a:b], dmin[a:b]
        rows["cell_id"].append(int(cid[a]))
        for name in FACTORS:
            rows[name].append(factor_cols[name][j])
        rows["trials"].append(b - a)
        rows["caught"].append(int(c.sum()))
        rows["feasible"].append(int(f.sum()))
        rows["efficiency"].append(float(c.sum() / f.sum()) if f.sum() else float("nan"))
        rows["caught_frame"].append(int(caught_f[a:b].sum()))
        rows["within_10cm"].append(int((~c & (d < 0.1)).sum()))
        rows["caught_infeasible"].append(int((c & ~f).sum()))
        rows["median_min_distance"].append(float(np.median(d)))
        rows["mean_min_distance"].append(float(np.mean(d)))
        tc = tcatch[a:b][c]
        rows["median_catch_time"].append(float(np.median(tc)) if tc.size else float("nan"))
        rows["mean_action_count"].append(float(np.mean(actions[a:b])))
    cols = {}
    for k, v in rows.items():
        if k in ("strategy", "timing", "pose", "limits", "grid"):
            cols[k] = np.array(v, dtype=object)
        elif k in ("rate", "noise") or k.startswith(("median", "mean", "efficiency")):
            cols[k] = np.array(v, dtype=float)
        else:
            cols[k] = np.array(v, dtype=np.int64)
    return table_from_columns(cols)


#: The headline condition: standard pose, centred grid; noise levels and rates shown.
HEADLINE_NOISE = (0.0, 0.01, 0.025)
HEADLINE_RATES = (30.0, 120.0)


def headline(summary: pa.Table, limits: str = "cyton", pose: str = "standard",
             grid: str = "centred") -> dict:
    """Caught / feasible / total per (strategy, timing) x (rate, noise) for one condition.

    Returns ``{"condition": {...}, "columns": [(rate, noise), ...], "rows":
    [{"strategy", "timing", "cells": [(caught, feasible, total) | None, ...]}]}``.
    """
    s = summary.to_pylist()
    sel = [r for r in s if r["limits"] == limits and r["pose"] == pose and r["grid"] == grid]
    columns = [(rate, noise) for rate in HEADLINE_RATES for noise in HEADLINE_NOISE]
    keys = []
    for r in sel:
        k = (r["strategy"], r["timing"])
        if k not in keys:
            keys.append(k)
    rows = []
    for strategy, timing in keys:
        cells = []
        for rate, noise in columns:
            hit = [r for r in sel if r["strategy"] == strategy and r["timing"] == timing
                   and r["rate"] == rate and r["noise"] == noise]
            cells.append((hit[0]["caught"], hit[0]["feasible"], hit[0]["trials"]) if hit else None)
        rows.append({"strategy": strategy, "timing": timing, "cells": cells})
    return {"condition": {"limits": limits, "pose": pose, "grid": grid},
            "columns": columns, "rows": rows}
