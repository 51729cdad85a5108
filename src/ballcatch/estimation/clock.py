"""Capture times from receive-time stamps: a regular-clock model (issue 13).

Motion-capture samples are *captured* on a regular clock (period dt, some
frames dropped) but often *stamped* when they are received: stamp = capture +
a non-negative network delay. At 6 m/s, 1 ms of stamp error is 6 mm — more
than the trackers' 1.5 mm position noise. :func:`capture_times` recovers the
capture instants from the stamps alone:

1. dt: among periods within 25 % of the median interval of the first ``seed``
   samples, the one whose stamp phases cluster best (a Rayleigh periodogram);
2. frame indices n_i assigned by rounding against the line s ≈ a + n dt
   fitted so far, in growing stages (the first ``seed`` samples, then 1.4
   times as many, ...), each stage refitting the line by least squares on the
   assigned indices (samples more than ``outlier`` x dt off the line do not
   enter the fit);
3. the offset is moved from the mean-delay line to its lower envelope (the
   ``envelope`` quantile of the residuals, 0.1): delays are >= 0, so the
   capture instant is the line's lower edge — the stamps' own clock, without
   the delay;
4. **fallback**: when the stamps do not look like a regular clock — fewer
   than ``min_samples`` samples, the residuals' spread (the 75 % quantile of
   |residual − median|) above ``max_spread`` x dt, the residuals' phases
   2π r/dt not clustered (mean resultant length below ``min_resultant``:
   about 0.6 for 1 ms delays at 250 Hz, ~1/√M for stamps without a
   clock), or a frame step above ``max_step`` frames — the raw stamps are returned unchanged;
5. and they are also kept when the spread is below ``min_jitter`` (0.45 ms, ~3 mm at
   6 m/s): such stamps are good enough, and their error need not be a delay — the
   simulator's frames, for one, are capture instants quantised to its 1 ms physics grid
   (±0.5 ms, symmetric), which the delay model would turn into a systematic error (it
   cost `auto` 17 of 130 noise-free catches at 120 Hz). Receive stamps with a third of
   the intervals > 1 ms off (issue 13's recordings) spread ~0.6 ms.

Arrays: ``stamps`` ``(N, W)`` s per row (trial or flight), increasing, NaN
padding at the end (or, online, at the start: any NaN entries are ignored);
the result has the same shape with NaN where the input is NaN. Every row is
independent and the work is vectorised over rows, so the estimators can refit
every frame (causal: row n uses only the stamps it is given). All times are
handled relative to each row's first finite stamp, so a clock near 1.7e9 s
loses no precision; the returned times are that first stamp plus the
relative capture time.

Measured on the synthetic artefact set (120–250 Hz, half-normal delay with
1 ms scale, 2 % frames lost, :mod:`ballcatch.throws.artefacts`): the
recovered times are within 0.15 ms of the capture instants (docs/real_flights.md).
"""

from __future__ import annotations

import numpy as np

#: Defaults of :func:`capture_times` (see the module docstring).
SEED = 16
OUTLIER = 0.4
ENVELOPE = 0.1
MIN_SAMPLES = 6
MAX_SPREAD = 0.35
MAX_STEP = 8
MIN_RESULTANT = 0.45
#: Stamps whose residual spread is below this (s) are kept as they are (see the docstring).
MIN_JITTER = 0.45e-3
#: Each stage covers this many times the samples of the one before.
GROWTH = 1.4
#: Candidate periods of the first stage: the median interval x (1 +- SEARCH), SEARCH_N values.
SEARCH = 0.25
SEARCH_N = 101


def _line(n: np.ndarray, s: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Weighted least-squares line s = a + b n per row: ``(a (N,), b (N,))``."""
    sw = w.sum(axis=1)
    mn = np.sum(w * n, axis=1) / np.maximum(sw, 1e-300)
    ms = np.sum(w * s, axis=1) / np.maximum(sw, 1e-300)
    dn = np.where(w > 0, n - mn[:, None], 0.0)
    b = np.sum(w * dn * (s - ms[:, None]), axis=1) / np.maximum(np.sum(w * dn * dn, axis=1), 1e-300)
    return ms - b * mn, b


def _assign(s: np.ndarray, fin: np.ndarray, a: np.ndarray, dt: np.ndarray) -> np.ndarray:
    """Frame indices ``(N, W)``: each stamp rounded against the line on its own. (Forcing
    them strictly increasing would carry one long delay's index error to every later sample;
    a sample that shares a frame with its neighbour is off the line and leaves the fit.)"""
    return np.where(fin, np.round((s - a[:, None]) / dt[:, None]), 0.0)


def capture_times(stamps: np.ndarray, **params) -> tuple[np.ndarray, np.ndarray]:
    """Capture times ``(N, W)`` s from receive stamps ``(N, W)`` s, and ``regular`` ``(N,)``:
    the row looked like a regular clock (else its stamps are returned as given)."""
    rel, first, regular = capture_offsets(stamps, **params)
    return first[:, None] + rel, regular


def capture_offsets(stamps: np.ndarray, *, seed: int = SEED, outlier: float = OUTLIER,
                    envelope: float = ENVELOPE, min_samples: int = MIN_SAMPLES,
                    max_spread: float = MAX_SPREAD, max_step: int = MAX_STEP,
                    min_resultant: float = MIN_RESULTANT, min_jitter: float = MIN_JITTER
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`capture_times` relative to each row's first finite stamp: ``(rel (N, W) s, first
    (N,) s, regular (N,))`` — exact differences for clocks near 1.7e9 s."""
    s_in = np.asarray(stamps, dtype=float)
    if s_in.ndim != 2:
        raise ValueError(f"need stamps (N, W), got shape {s_in.shape}")
    fin = np.isfinite(s_in)
    count = fin.sum(axis=1)
    first = np.where(count > 0, np.nanmin(np.where(fin, s_in, np.inf), axis=1), 0.0)
    first = np.where(np.isfinite(first), first, 0.0)
    s = np.where(fin, s_in - first[:, None], 0.0)
    n_rows, w_len = s.shape
    order = np.where(fin, np.cumsum(fin, axis=1) - 1, w_len)  # rank of each finite sample
    # 1. dt from the median interval of the first `seed` samples
    ds = np.diff(np.where(fin, s, np.nan), axis=1)
    early = (order[:, 1:] < seed) & np.isfinite(ds) & (ds > 0)
    dt = nan_quantile_rows(np.where(early, ds, np.nan), 0.5) if w_len > 1 else np.zeros(n_rows)
    dt = np.where(np.isfinite(dt) & (dt > 0), dt, 1.0)
    dt = _period(s, fin & (order < seed), dt)
    a = np.zeros(n_rows)
    # 2. growing stages
    stage = seed
    n = np.zeros_like(s)
    while True:
        n = _assign(s, fin, a, dt)
        res = s - a[:, None] - n * dt[:, None]
        w = (fin & (order < stage) & (np.abs(res - _masked_median(res, fin & (order < stage))
                                             [:, None]) <= outlier * dt[:, None])).astype(float)
        enough = w.sum(axis=1) >= 3
        a_new, b_new = _line(n, s, w)
        ok = enough & np.isfinite(b_new) & (b_new > 0)
        a, dt = np.where(ok, a_new, a), np.where(ok, b_new, dt)
        if stage >= w_len:
            break
        stage = int(np.ceil(stage * GROWTH))
    n = _assign(s, fin, a, dt)
    res = np.where(fin, s - a[:, None] - n * dt[:, None], np.nan)
    # 3. lower envelope; 4. fallback
    low = nan_quantile_rows(np.where(fin, res, np.nan), envelope) if w_len else a
    med = nan_quantile_rows(res, 0.5) if w_len else a
    spread = nan_quantile_rows(np.abs(res - med[:, None]), 0.75) if w_len else a
    steps = np.diff(np.where(fin, n, np.nan), axis=1)
    big_step = np.any(np.isfinite(steps) & (steps > max_step), axis=1)
    ph = 2.0 * np.pi * np.where(fin, res, 0.0) / dt[:, None]
    resultant = np.abs(np.sum(np.where(fin, np.exp(1j * ph), 0.0), axis=1)) / np.maximum(count, 1)
    regular = (count >= min_samples) & (spread <= max_spread * dt) & ~big_step
    regular &= resultant >= min_resultant
    regular &= spread >= min_jitter  # too little jitter to be worth a model
    regular &= np.isfinite(low) & np.isfinite(spread)
    rel = a[:, None] + np.where(np.isfinite(low), low, 0.0)[:, None] + n * dt[:, None]
    out = np.where(regular[:, None], rel, s)
    return np.where(fin, out, np.nan), first, regular


def _period(s: np.ndarray, mask: np.ndarray, dt: np.ndarray) -> np.ndarray:
    """The period ``(N,)`` among the median interval x (1 +- SEARCH) whose phases of the masked
    stamps cluster best (largest mean resultant of exp(2 pi i s / dt)): robust to the
    delays and to dropped frames, which a median interval is not at 1 ms jitter on 4 ms."""
    cand = dt[:, None] * (1.0 + np.linspace(-SEARCH, SEARCH, SEARCH_N))[None, :]  # (N, C)
    # the first SEED finite stamps lie in the first SEED columns unless NaN precede them; a
    # width independent of the other rows keeps every row's numbers those of the row alone
    width = SEED if not mask[:, SEED:].any() else mask.shape[1]
    ph = 2.0 * np.pi * s[:, None, :width] / cand[:, :, None]  # (N, C, width)
    m = mask[:, None, :width]
    r = np.abs(np.sum(np.where(m, np.cos(ph), 0.0), axis=2) + 1j * np.sum(
        np.where(m, np.sin(ph), 0.0), axis=2))
    best = cand[np.arange(s.shape[0]), np.argmax(r, axis=1)]
    return np.where(mask.sum(axis=1) >= 3, best, dt)


def _masked_median(x: np.ndarray, mask: np.ndarray) -> np.ndarray:
    m = nan_quantile_rows(np.where(mask, x, np.nan), 0.5) if x.shape[1] else np.zeros(len(x))
    return np.where(np.isfinite(m), m, 0.0)


def nan_quantile_rows(x: np.ndarray, q: float) -> np.ndarray:
    """``np.nanquantile(x, q, axis=1)`` (linear method) of ``x`` ``(N, W)`` by one sort: NaN
    for an all-NaN row, no warning. NumPy's version masks each row and costs ~0.5 ms per
    call on small rows; this one is a few µs (the batch fit calls it every frame)."""
    x = np.asarray(x, dtype=float)
    srt = np.sort(x, axis=1)  # NaN last
    n = np.sum(np.isfinite(x), axis=1)
    pos = q * np.maximum(n - 1, 0)
    lo = np.floor(pos).astype(np.int64)
    hi = np.minimum(lo + 1, np.maximum(n - 1, 0))
    a = np.take_along_axis(srt, lo[:, None], axis=1)[:, 0]
    b = np.take_along_axis(srt, hi[:, None], axis=1)[:, 0]
    t = pos - lo
    if q == 0.5:  # as np.nanmedian: the mean of the two middle values
        out = np.where(t > 0, (a + b) / 2.0, a)
    else:  # NumPy's lerp, from the nearer end
        out = np.where(t >= 0.5, b - (b - a) * (1.0 - t), a + (b - a) * t)
    return np.where(n > 0, out, np.nan)


def capture_times_1d(t: np.ndarray, **params) -> np.ndarray:
    """:func:`capture_times` for one flight: stamps ``(M,)`` s -> capture times ``(M,)`` s."""
    t = np.asarray(t, dtype=float)
    if t.ndim != 1:
        raise ValueError(f"need stamps (M,), got shape {t.shape}")
    return capture_times(t[None], **params)[0][0]
