"""Selected trials re-run alone with logs, for the report's 3D replay.

Each selected trial is re-simulated with :func:`ballcatch.sim.simulate_trial`
from its recorded seed (``log=True``); the re-run's record is checked against
the trial table row (the "any trial re-runnable alone" promise), and the
per-frame logs become the JSON the report's viewer draws.
"""

from __future__ import annotations

import numpy as np
import pyarrow as pa

from ballcatch.sim import simulate_trial
from ballcatch.strategies import Status
from ballcatch.study.conditions import (
    STUDY_ARM,
    cell_estimator,
    grid_throws,
    limit_arm,
    pose_q,
    sim_config,
)
from ballcatch.study.design import format_level
from ballcatch.study.tables import series_of
from ballcatch.throws.drag import drag_trajectory

MAX_TRIALS = 8


def select_trials(trials: pa.Table, max_trials: int = MAX_TRIALS) -> list[dict]:
    """Pick trials worth watching: per (strategy, timing) of the headline-like condition,
    one caught (median catch time) and one feasible miss (closest approach).

    The condition: standard pose, Cyton limits, centred grid, 30 Hz, noise 0.01 m, or
    the closest available levels.
    """
    rows = trials.select(["cell_id", "strategy", "timing", "rate", "noise", "pose", "limits",
                          "grid", "estimator", "motion", "drag", "throw_index", "seed",
                          "caught", "catch_time", "min_distance", "feasible"]).to_pylist()
    if not rows:
        return []

    def prefer(key, wanted):
        vals = sorted({r[key] for r in rows}, key=lambda v: (v != wanted, str(v)))
        return vals[0]

    cond = {}
    for key, wanted in (("pose", "standard"), ("limits", "cyton"), ("grid", "centred"),
                        ("rate", 30.0), ("drag", "none")):
        cond[key] = prefer(key, wanted)
    noises = sorted({r["noise"] for r in rows}, key=lambda v: abs(v - 0.01))
    cond["noise"] = noises[0]
    sel = [r for r in rows if all(r[k] == v for k, v in cond.items())]
    picks: list[dict] = []
    combos = []
    for r in sel:
        if series_of(r) not in combos:
            combos.append(series_of(r))
    for key in combos:
        mine = [r for r in sel if series_of(r) == key]
        caught = sorted((r for r in mine if r["caught"]), key=lambda r: (r["catch_time"],
                                                                         r["throw_index"]))
        if caught:
            picks.append(caught[len(caught) // 2])
        missed = sorted((r for r in mine if not r["caught"] and r["feasible"]),
                        key=lambda r: (r["min_distance"], r["throw_index"]))
        if missed:
            picks.append(missed[0])
    return picks[:max_trials]


def _round(a, nd=5):
    return np.round(np.asarray(a, dtype=float), nd).tolist()


def rerun(row: dict):
    """Re-simulate one trial-table row with logs: ``(record, config, throw p0, v)``."""
    throws = grid_throws(row["grid"])
    i = int(row["throw_index"])
    est = cell_estimator(row.get("estimator", "ls"), row["noise"], row.get("drag", "none"))
    cfg = sim_config(row["strategy"], row["timing"], row["rate"], est,
                     row.get("motion", "velocity"), row.get("drag", "none"))
    rec = simulate_trial(cfg, throws.p0[i], throws.v[i], q0=pose_q(row["pose"]),
                         max_speed=limit_arm(row["limits"]).max_speed, noise=row["noise"],
                         seed=int(row["seed"]), log=True)
    return rec, cfg, throws.p0[i], throws.v[i]


def replay_trial(row: dict) -> dict:
    """Re-run one trial (a trial-table row) with logs; the viewer's JSON for it."""
    rec, cfg, _, _ = rerun(row)
    throws = grid_throws(row["grid"])
    i = int(row["throw_index"])
    lg = rec.logs
    matches = (rec.caught == row["caught"] and rec.min_distance == row["min_distance"]
               and rec.catch_time == row["catch_time"])
    catch_ball = None
    if rec.caught:
        t = rec.catch_time
        if cfg.drag is None:
            catch_ball = _round(throws.p0[i] + throws.v[i] * t
                                - np.array([0, 0, 0.5 * cfg.g]) * t * t)
        else:
            pos, _ = drag_trajectory(throws.p0[i][None], throws.v[i][None], np.array([t]),
                                     cfg.drag, g=cfg.g)
            catch_ball = _round(pos[0, 0])
    extra = "".join(f"/{row[k]}" for k, d in (("estimator", "ls"), ("motion", "velocity"))
                    if row.get(k, d) != d)
    drag = "" if row.get("drag", "none") == "none" else f", drag {row['drag']}"
    label = (f"{row['strategy']}/{row['timing']}{extra}{drag}, throw {i} "
             f"({'caught' if rec.caught else 'missed'}), "
             f"noise {format_level('noise', row['noise'])} m, "
             f"{format_level('rate', row['rate'])} Hz")
    return {
        "label": label, "cell_id": int(row["cell_id"]), "throw_index": i,
        "seed": str(int(row["seed"])), "matches_table": bool(matches),
        "p0": _round(throws.p0[i]), "v": _round(throws.v[i]), "g": cfg.g,
        "end_time": rec.end_time, "caught": rec.caught,
        "catch_time": rec.catch_time if rec.caught else None, "catch_ball": catch_ball,
        "min_distance": rec.min_distance,
        "t": _round(lg["t"]), "q": _round(lg["q"]), "ball": _round(lg["ball"]),
        "measured": _round(lg["measured"]), "valid": np.asarray(lg["valid"], bool).tolist(),
        "coef": _round(lg["coef"], 6), "t_ref": _round(lg["t_ref"]),
        "pred_ok": np.asarray(lg["pred_ok"], bool).tolist(),
        "catch_point": _round(lg["catch_point"]),
        "has_catch_point": np.asarray(lg["has_catch_point"], bool).tolist(),
        "status": np.asarray(lg["status"], int).tolist(),
    }


def replay_payload(rows: list[dict]) -> dict:
    """The JSON for the viewer: arm link lengths, status names and the re-run trials."""
    return {
        "arm": {"L1": STUDY_ARM.L1, "L2": STUDY_ARM.L2, "L3": STUDY_ARM.L3},
        "status_names": {int(s): s.name.lower() for s in Status},
        "trials": [replay_trial(r) for r in rows],
    }
