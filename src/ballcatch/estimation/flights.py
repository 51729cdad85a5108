"""Whole flights through an estimator: ``fit_flight(t, xyz)`` and padded batches.

A flight is ``t`` ``(M,)`` s (increasing; any clock, e.g. receive times near
1.7e9 s) and ``xyz`` ``(M, 3)`` m (any frame; give the estimator the gravity
vector of that frame). Flights of unequal length go into one batch padded to
the longest, F flights x M samples:

* ``t`` ``(F, M)``: the flight's sample times, then **NaN** for the padding;
* ``xyz`` ``(F, M, 3)``: the samples, then **NaN**.

A padded entry is fed as an invalid frame with a non-finite time: estimators
neither use it nor count it as rejected, and do not advance their state to
it, so a padded flight gives the same prediction as the flight alone (test).
A NaN *inside* a flight (a lost sample) is likewise skipped. :func:`pad_flights`
builds the arrays from a list of flights.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ballcatch.estimation.base import Estimator, Prediction


def pad_flights(flights: Sequence[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """NaN-padded ``t`` ``(F, M)`` s, ``xyz`` ``(F, M, 3)`` m from ``[(t_i, xyz_i)]``.
    """
    if not flights:
        raise ValueError("no flights to pad")
    m = max(len(t) for t, _ in flights)
    t_out = np.full((len(flights), m), np.nan)
    p_out = np.full((len(flights), m, 3), np.nan)
    for i, (t, p) in enumerate(flights):
        t, p = np.asarray(t, dtype=float), np.asarray(p, dtype=float)
        if t.ndim != 1 or p.shape != (t.size, 3):
            raise ValueError(f"flight {i}: need t (M,) and xyz (M, 3), got {t.shape}, {p.shape}")
        t_out[i, : t.size], p_out[i, : t.size] = t, p
    return t_out, p_out


def _estimator(estimator: str | Estimator, params: dict) -> Estimator:
    if isinstance(estimator, str):
        from ballcatch.estimation.registry import make_estimator

        return make_estimator(estimator, **params)
    if params:
        raise ValueError("parameters go with a registered name, not with an estimator instance")
    return estimator


def _check(t: np.ndarray, xyz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    t, xyz = np.asarray(t, dtype=float), np.asarray(xyz, dtype=float)
    if t.ndim != 2 or xyz.shape != t.shape + (3,):
        raise ValueError(f"need t (F, M) and xyz (F, M, 3), got {t.shape} and {xyz.shape}")
    d = np.diff(t, axis=1)
    if np.any(d[np.isfinite(d)] < 0):
        raise ValueError("sample times must increase within each flight")
    return t, xyz


def predictions_at(estimator: str | Estimator, t: np.ndarray, xyz: np.ndarray,
                   cuts: np.ndarray, **params) -> list[Prediction]:
    """Predictions from the samples with time <= each cut: ``cuts`` ``(F, K)`` s -> K predictions.

    ``t`` ``(F, M)``, ``xyz`` ``(F, M, 3)`` padded as in the module docstring.
    Prediction k of flight f is the estimator's after its last sample at or
    before ``cuts[f, k]`` (not ok when there is none). One pass over the samples.
    """
    t, xyz = _check(t, xyz)
    cuts = np.asarray(cuts, dtype=float)
    if cuts.ndim != 2 or cuts.shape[0] != t.shape[0]:
        raise ValueError(f"cuts must be (F, K) with F = {t.shape[0]}, got {cuts.shape}")
    est = _estimator(estimator, params)
    f, m = t.shape
    est.reset(f)
    out: list[Prediction | None] = [None] * cuts.shape[1]
    fields: list[dict] = [{} for _ in range(cuts.shape[1])]
    horizon = cuts.max(axis=1)
    for j in range(m):
        tj = t[:, j]
        finite = np.isfinite(tj)
        feed = finite & (tj <= horizon)
        est.update(np.where(feed, tj, np.nan), xyz[:, j], feed & np.all(np.isfinite(xyz[:, j]), 1))
        nxt = t[:, j + 1] if j + 1 < m else np.full(f, np.nan)
        for k in range(cuts.shape[1]):
            c = cuts[:, k]
            done = feed & (tj <= c) & ~(np.isfinite(nxt) & (nxt <= c))
            if done.any():
                pr = est.prediction()
                _capture(fields[k], pr, done)
    for k in range(cuts.shape[1]):
        out[k] = _assemble(fields[k], f)
    return out  # type: ignore[return-value]


def _capture(store: dict, pr: Prediction, rows: np.ndarray) -> None:
    n = rows.size
    for name, val in (("coef", pr.coef), ("t_ref", pr.t_ref), ("ok", pr.ok),
                      ("cov", pr.cov if pr.cov is not None else np.zeros((n, 3, 3, 3)))):
        if name not in store:
            store[name] = np.zeros_like(val)
        store[name][rows] = val[rows]


def _assemble(store: dict, f: int) -> Prediction:
    if not store:
        return Prediction(coef=np.zeros((f, 3, 3)), t_ref=np.zeros(f), ok=np.zeros(f, bool),
                          cov=np.zeros((f, 3, 3, 3)))
    return Prediction(coef=store["coef"], t_ref=store["t_ref"], ok=store["ok"], cov=store["cov"])


def fit_flights(estimator: str | Estimator, t: np.ndarray, xyz: np.ndarray,
                until: np.ndarray | None = None, **params) -> Prediction:
    """The prediction after every sample of each padded flight.

    ``until`` ``(F,)`` s: only the samples at or before it.
    """
    t, _ = _check(t, xyz)
    cut = (np.full(t.shape[0], np.inf) if until is None
           else np.broadcast_to(np.asarray(until, dtype=float), t.shape[:1]))
    return predictions_at(estimator, t, xyz, cut[:, None], **params)[0]


def fit_flight(t: np.ndarray, xyz: np.ndarray, estimator: str | Estimator = "auto",
               until: float | None = None, *, capture: bool = False, **params) -> Prediction:
    """Fit one flight: ``t`` ``(M,)`` s, ``xyz`` ``(M, 3)`` m; a Prediction with N = 1.

    ``estimator``: a registered name (with keyword ``params``, e.g.
    ``gravity=``) or an instance. ``until`` (s): use only samples at or before it.
    ``capture``: first map the receive stamps of the *whole* flight to capture times
    (:func:`ballcatch.estimation.clock.capture_times_1d`; unchanged where they do not look
    like a regular clock) — for the per-frame filters, which cannot revise a stamp once
    used (``batch-drag`` does this itself, causally, on its window); ``until`` then
    refers to the capture times. Offline: the stamps after ``until`` inform the clock fit.
    """
    t, xyz = np.asarray(t, dtype=float), np.asarray(xyz, dtype=float)
    if t.ndim != 1 or xyz.shape != (t.size, 3):
        raise ValueError(f"need t (M,) and xyz (M, 3), got {t.shape} and {xyz.shape}")
    if capture:
        from ballcatch.estimation.clock import capture_times_1d

        t = capture_times_1d(t)
    return fit_flights(estimator, t[None], xyz[None], None if until is None else [until], **params)
