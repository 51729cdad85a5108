"""``auto``: a bank of estimators, predicting with the one that has predicted best so far.

No single estimator is best on every data set (drag differs by ball; a
drag-free filter wins on a light-drag ball, a drag filter with the right k on
a heavier one). :class:`AutoEstimator` runs C candidates side by side on the
same samples and scores each by how well its *own earlier predictions*
predicted the samples that then came (prequential scoring): for a new valid
sample p at t, per candidate, the prediction it made about ``lead`` s before
(the newest stored one at least ``lead`` old; before that much time has
passed, the oldest stored one) is evaluated at t, and the squared error
added to its score. Only samples where every candidate had such a prediction
count, so the scores compare like with like; the scores decay with the
time constant ``memory`` (0.15 s), so the errors of predictions made from a
release-phase start, which all candidates share, fade. The prediction of
``auto`` is, per trial, that of the first candidate (the default, the
windowed batch fit ``batch-drag``) unless another one's score is below
``margin`` (0.5) x the default's — then the best-scored one's. The other
candidates: the adaptive drag EKF and two drag-free fits (``kf+gate``, ``ls``)
for balls with little drag.

Measured (benchmarks/bench_real_flights.py, docs/real_flights.md): on the
synthetic artefact set and the shared bags the default is (nearly) never
beaten by that margin, so ``auto`` (nearly) equals ``batch-drag`` there; a
pure best-score selection (``margin=1``) was worse on the synthetic set
(0.117 vs 0.057 m median at 0.25 s, with the EKF as default), because
lead-time errors made early in a flight are dominated by the release phase
rather than by the model.

**Noisy data** (2026-12-18): the batch fit is built for motion-capture-grade samples
(mm noise); above about a centimetre (RealSense-grade cameras) its narrow drag prior
and release trimming cost, and the gated adaptive EKF predicts better (shared bags after
0.25 s: 0.126 / 0.375 m median / p90 against 0.142 / 0.453; synthetic flights at 2 cm and
28–55 Hz: 0.161 / 0.267 against 0.190 / 0.294). So while the default's own residual
estimate of the measurement noise exceeds ``noisy_sigma`` (0.008 m), the default of that
trial is ``noisy_default`` (``ekf-drag-adapt+gate``) instead; at mm noise nothing changes
(docs/real_flights.md has the table).

A wrong model shows up in the lead-time errors: they measure exactly what the
strategies use (the path some time ahead), so the selection tracks the best
candidate on each flight, at the price of a few frames of lag after a switch.
Cost: C estimators plus C predictions per frame (the drag filters' dominate).
"""

from __future__ import annotations

import numpy as np

from ballcatch.estimation.base import Estimator, Prediction

#: Default candidates (registered names) and lead time (s) of the scoring.
AUTO_CANDIDATES = ("batch-drag", "ekf-drag-adapt+gate", "kf+gate", "ls")
LEAD = 0.2
#: Time constant (s) of the scores' exponential forgetting: recent errors count most.
MEMORY = 0.15
#: Another candidate replaces the first only when its score is below this share of the first's.
MARGIN = 0.5
#: Stored predictions per candidate (ring buffer), enough for ``lead`` at 250 Hz.
RING = 64
#: Above this measurement noise (m, the default's own estimate) the default is NOISY_DEFAULT.
NOISY_SIGMA = 0.008
NOISY_DEFAULT = "ekf-drag-adapt+gate"


class AutoEstimator:
    """Prequential selection among ``candidates`` (name -> estimator), module docstring.

    ``lead`` (s): how far ahead the scored predictions were made. ``memory``
    (s): the scores forget exponentially with this time constant. ``ring``:
    predictions kept per candidate (>= lead x the frame rate). ``noisy_sigma`` (m) and
    ``noisy_default`` (a candidate's name): the default while the first candidate's
    noise estimate exceeds ``noisy_sigma`` (None, or a name not among the candidates: off).
    """

    def __init__(self, candidates: dict[str, Estimator], *, lead: float = LEAD,
                 memory: float = MEMORY, margin: float = MARGIN, ring: int = RING,
                 noisy_sigma: float | None = NOISY_SIGMA,
                 noisy_default: str | None = NOISY_DEFAULT):
        if not candidates:
            raise ValueError("auto needs at least one candidate estimator")
        for what, val in (("lead", lead), ("memory", memory)):
            if not (np.isfinite(val) and val > 0):
                raise ValueError(f"{what} must be > 0 s, got {val!r}")
        self.memory = float(memory)
        if not (np.isfinite(margin) and 0 < margin <= 1):
            raise ValueError(f"margin must be in (0, 1], got {margin!r}")
        self.margin = float(margin)
        if not (isinstance(ring, (int, np.integer)) and ring >= 2):
            raise ValueError(f"ring must be an integer >= 2, got {ring!r}")
        if noisy_sigma is not None and not (np.isfinite(noisy_sigma) and noisy_sigma > 0):
            raise ValueError(f"noisy_sigma must be > 0 m or None, got {noisy_sigma!r}")
        self.names = tuple(candidates)
        self.candidates = tuple(candidates.values())
        use = (noisy_sigma is not None and noisy_default in self.names[1:]
               and hasattr(self.candidates[0], "noise_variance"))
        self.noisy_sigma = float(noisy_sigma) if use else None
        self._noisy_index = self.names.index(noisy_default) if use else 0
        self.lead = float(lead)
        self.ring = int(ring)
        self.name = "auto"
        self.reset(1)

    def reset(self, n: int) -> None:
        c, m = len(self.candidates), self.ring
        for est in self.candidates:
            est.reset(n)
        self._coef = np.zeros((m, n, c, 3, 3))
        self._tref = np.zeros((m, n, c))
        self._ok = np.zeros((m, n, c), dtype=bool)
        self._made = np.full((m, n), -np.inf)  # time each stored prediction was made
        self._head = 0
        self._t_last = np.full(n, -np.inf)
        self._score = np.zeros((n, c))
        self._t_score = np.full(n, np.nan)
        self._n_scored = np.zeros(n, dtype=np.int64)
        self._latest = [est.prediction() for est in self.candidates]

    @property
    def default(self) -> np.ndarray:
        """``(N,)`` index of each trial's default candidate: the first, or ``noisy_default``
        while the first's measurement-noise estimate exceeds ``noisy_sigma``."""
        n = self._score.shape[0]
        if self.noisy_sigma is None:
            return np.zeros(n, dtype=np.int64)
        var = np.asarray(self.candidates[0].noise_variance()[0], dtype=float)
        noisy = np.isfinite(var) & (var > self.noisy_sigma**2)
        return np.where(noisy, self._noisy_index, 0)

    @property
    def selected(self) -> np.ndarray:
        """``(N,)`` index into :attr:`names` of the candidate whose prediction is used: the
        best-scored one if its score is below ``margin`` x the default's, else the
        default (:attr:`default`)."""
        best = np.argmin(self._score, axis=1)
        rows = np.arange(best.size)
        default = self.default
        switch = self._score[rows, best] < self.margin * self._score[rows, default]
        return np.where(switch, best, default)

    @property
    def scores(self) -> np.ndarray:
        """``(N, C)`` exponentially weighted sums of squared lead-time errors (m²)."""
        return self._score.copy()

    def _pick(self, attr: str) -> np.ndarray:
        vals = np.stack([np.asarray(getattr(e, attr, np.zeros(self._t_last.size, np.int64)))
                         for e in self.candidates], axis=1)
        return vals[np.arange(vals.shape[0]), self.selected]

    @property
    def n_samples(self) -> np.ndarray:
        return self._pick("n_samples")

    @property
    def n_rejected(self) -> np.ndarray:
        return self._pick("n_rejected")

    @property
    def n_gated(self) -> np.ndarray:
        return self._pick("n_gated")

    def _score_sample(self, t: np.ndarray, p: np.ndarray, use: np.ndarray) -> None:
        made = self._made  # (M, N)
        older = np.isfinite(made) & (made < t[None, :])
        old_enough = older & (made <= (t - self.lead)[None, :])
        newest_old = np.where(old_enough, made, -np.inf).max(axis=0)
        oldest = np.where(older, made, np.inf).min(axis=0)
        target = np.where(np.isfinite(newest_old), newest_old, oldest)  # (N,)
        have = use & np.isfinite(target)
        j = np.argmax(made == target[None, :], axis=0)  # ring slot per trial
        rows = np.arange(t.size)
        coef, tref, ok = self._coef[j, rows], self._tref[j, rows], self._ok[j, rows]
        tau = (t[:, None] - tref)[..., None]  # (N, C, 1)
        pos = coef[..., 0] + tau * (coef[..., 1] + tau * coef[..., 2])  # (N, C, 3)
        err2 = np.sum((pos - p[:, None, :]) ** 2, axis=-1)
        count = have & ok.all(axis=1)
        dt = np.where(np.isfinite(self._t_score), t - self._t_score, 0.0)
        decay = np.where(count, np.exp(-np.maximum(dt, 0.0) / self.memory), 1.0)
        self._score = decay[:, None] * self._score + np.where(count[:, None], err2, 0.0)
        self._t_score = np.where(count, t, self._t_score)
        self._n_scored += count

    def update(self, t: np.ndarray, p: np.ndarray, valid: np.ndarray) -> None:
        t = np.asarray(t, dtype=float)
        p = np.asarray(p, dtype=float)
        valid = np.asarray(valid, dtype=bool)
        use = valid & np.isfinite(t) & np.all(np.isfinite(p), axis=1) & (t >= self._t_last)
        self._score_sample(t, np.where(use[:, None], p, 0.0), use)
        for est in self.candidates:
            est.update(t, p, valid)
        self._latest = [est.prediction() for est in self.candidates]
        adv = np.isfinite(t) & (t > self._t_last)
        h = self._head
        self._coef[h] = np.stack([pr.coef for pr in self._latest], axis=1)
        self._tref[h] = np.stack([pr.t_ref for pr in self._latest], axis=1)
        self._ok[h] = np.stack([pr.ok for pr in self._latest], axis=1) & adv[:, None]
        self._made[h] = np.where(adv, t, -np.inf)
        self._head = (h + 1) % self.ring
        self._t_last = np.where(adv, t, self._t_last)

    def prediction(self) -> Prediction:
        sel = self.selected
        rows = np.arange(sel.size)
        coef = np.stack([pr.coef for pr in self._latest], axis=1)[rows, sel]
        t_ref = np.stack([pr.t_ref for pr in self._latest], axis=1)[rows, sel]
        ok = np.stack([pr.ok for pr in self._latest], axis=1)[rows, sel]
        covs = [pr.cov if pr.cov is not None else np.zeros(pr.coef.shape + (3,))
                for pr in self._latest]
        cov = np.stack(covs, axis=1)[rows, sel]
        return Prediction(coef=coef, t_ref=t_ref, ok=ok, cov=cov)
