"""``batch-drag``: a windowed maximum-likelihood fit of the dragged ball, every frame.

Model (gravity-aligned frame, m, s): p'' = −g e_z − k |v| v. Unknowns per trial:
the state x = (p, v) at the newest stamp and log k. Each frame the last
``window`` samples are refitted by Gauss–Newton (``iterations`` steps,
warm-started from the previous frame's solution propagated to the new
stamp), which is closer to the Cramér–Rao bound than an EKF linearised at
noisy early states, and lets the three corrections below revise the past:

* **capture times** (``clock``): the samples' stamps are mapped to capture
  instants by the regular-clock model of :mod:`ballcatch.estimation.clock`
  (refitted on the window every frame — causal; raw stamps where the stamps
  do not look like a regular clock). Receive-time delays of ~1 ms are 6 mm
  at 6 m/s, four times the position noise of a motion-capture system;
* **release phase** (``trim_span``, ``trim_z2``): the first samples of a
  throw still ride in the hand. Among the samples within ``trim_span`` s of
  the window's first one, the leading run whose normalised squared residuals
  z² = |r|²/σ² exceed ``trim_z2`` on balance (the prefix minimising
  Σ (``trim_z2`` − z²)) is dropped; at least ``min_samples`` stay;
* **outliers**: Huber weights on the 3-D residual at ``huber`` σ. σ is
  ``sigma`` or estimated robustly every frame (median of |r|² over the later
  half of the kept samples / 2.366, the χ²₃ median, times 3n/(3n − 7) for the
  fitted parameters; floored at ``sigma_floor``).

**Prior on k** (``k``, ``k_log_std``): log-normal, median ``k`` (default 1.6 x
the tennis preset) and σ(log k) = 0.25 — about 1.0–2.6 x tennis at ±2σ, the
range of real balls in issue 13 (the tennis preset to ~2.4 x). Overridable
(``k=``, ``k_log_std=``); it regularises k on short windows, where k alone is
poorly identified (±15–40 % from 0.2 s of samples).

Integration: from the newest stamp over equal RK4 steps of at most ``max_step`` (backwards,
and forwards for a capture instant the clock model puts after it), with the
sensitivities ∂p/∂(v, k) of
:func:`~ballcatch.estimation.drag_dynamics.rk4_sensitivity_step`, and cubic Hermite
interpolation of p and ∂p/∂(v, k) at the samples (error < 1e-8 m at 1/30 s). The
covariance of (p, v, k) is the inverse Gauss–Newton information (with the
prior). Prediction: as :class:`~ballcatch.estimation.drag.DragFilter` (the
quadratic fitted over the future path's window; frame-invariant), from this
state and covariance.

Cost per frame: ``iterations`` x (window span / ``max_step``) RK4 steps with
sensitivities, plus the clock fit and one drag-filter prediction
(docs/estimation.md). ``every`` = m refits a trial only at every m-th sample
(in between its state is propagated to the new stamp, the sample is stored
for the next refit): about m times cheaper.
"""

from __future__ import annotations

import numpy as np

from ballcatch.estimation.base import SampleCounters
from ballcatch.estimation.clock import capture_offsets, nan_quantile_rows
from ballcatch.estimation.drag import DragFilter
from ballcatch.estimation.drag_dynamics import DragPrediction, rk4_sensitivity_step
from ballcatch.estimation.kalman import SIGMA_FLOOR
from ballcatch.throws.drag import BALLS
from ballcatch.throws.projectile import G

#: Prior of k: median (1/m) and std of log k (see the module docstring).
PRIOR_K = 1.6 * BALLS["tennis"].k
PRIOR_LOG_STD = 0.25
#: Defaults: samples kept, Gauss–Newton steps per frame, Huber threshold (sigmas),
#: release trimming span (s) and threshold (z²), longest RK4 step (s).
WINDOW = 96
ITERATIONS = 2
HUBER = 3.0
TRIM_SPAN = 0.12
TRIM_Z2 = 25.0
TRIM_MARGIN = 0.02
MAX_STEP = 1.0 / 30.0
CHI2_3_MEDIAN = 2.366
#: Extra Gauss–Newton steps of a trial's first fit.
START_ITERATIONS = 2


class BatchDragFit(SampleCounters):
    """Windowed Gauss–Newton fit of (p, v, log k) (module docstring); batched over N trials."""

    def __init__(self, *, k: float = PRIOR_K, k_log_std: float = PRIOR_LOG_STD,
                 sigma: float | None = None, sigma_floor: float = SIGMA_FLOOR,
                 window: int = WINDOW, iterations: int = ITERATIONS, huber: float = HUBER,
                 trim_span: float = TRIM_SPAN, trim_z2: float = TRIM_Z2,
                 trim_margin: float = TRIM_MARGIN, clock: bool = True,
                 min_samples: int = 4, every: int = 1, max_step: float = MAX_STEP, g: float = G,
                 **prediction):
        for name, val in (("k", k), ("k_log_std", k_log_std), ("sigma_floor", sigma_floor),
                          ("huber", huber), ("trim_z2", trim_z2), ("max_step", max_step)):
            if not (np.isfinite(val) and val > 0):
                raise ValueError(f"{name} must be > 0, got {val!r}")
        if sigma is not None and not (np.isfinite(sigma) and sigma > 0):
            raise ValueError(f"sigma must be a positive number of metres or None, got {sigma!r}")
        for name, val in (("trim_span", trim_span), ("trim_margin", trim_margin)):
            if not (np.isfinite(val) and val >= 0):
                raise ValueError(f"{name} must be >= 0 s, got {val!r}")
        for name, val, lo in (("window", window, 8), ("iterations", iterations, 1),
                              ("every", every, 1), ("min_samples", min_samples, 4)):
            if not (isinstance(val, (int, np.integer)) and val >= lo):
                raise ValueError(f"{name} must be an integer >= {lo}, got {val!r}")
        if min_samples > window:
            raise ValueError(f"min_samples ({min_samples}) must not exceed window ({window})")
        self.k_prior, self.k_log_std = float(k), float(k_log_std)
        self.sigma, self.sigma_floor = sigma, float(sigma_floor)
        self.window, self.iterations, self.huber = int(window), int(iterations), float(huber)
        self.trim_span, self.trim_z2, self.clock = float(trim_span), float(trim_z2), bool(clock)
        self.trim_margin = float(trim_margin)
        self.min_samples, self.max_step, self.g = int(min_samples), float(max_step), float(g)
        self.every = int(every)
        try:
            self._path = DragFilter("tennis", estimate_k=True, g=g, **prediction)
        except TypeError as exc:
            raise TypeError(f"unexpected keyword: {exc}") from None
        self.name = "batch-drag"
        self.reset(1)

    def reset(self, n: int) -> None:
        w = self.window
        self._bt = np.full((n, w), np.nan)  # stamps, oldest first, NaN = empty
        self._bp = np.zeros((n, w, 3))
        self._count = np.zeros(n, dtype=np.int64)
        self._init = np.zeros(n, dtype=bool)
        self._t = np.full(n, -np.inf)  # newest stamp
        self._x = np.zeros((n, 7))  # p, v, log k at self._t
        self._P = np.zeros((n, 7, 7))  # covariance of (p, v, k)
        self._kept = np.zeros((n, w), dtype=bool)
        self._sig2 = np.zeros(n)
        self._reset_counters(n)
        self._path.reset(n)

    @property
    def k(self) -> np.ndarray:
        """``(N,)`` fitted drag constant (1/m); the prior median before a fit."""
        return np.where(self._init, np.exp(self._x[:, 6]), self.k_prior)

    @property
    def n_samples(self) -> np.ndarray:
        """``(N,)`` samples taken and not refused now (n_gated): those the fit uses, plus any
        that slid out of the window."""
        return self._n - self._gated

    @property
    def n_gated(self) -> np.ndarray:
        """``(N,)`` samples of the window not used now (trimmed release phase, Huber weight
        below 1/3)."""
        return self._gated

    def update(self, t: np.ndarray, p: np.ndarray, valid: np.ndarray) -> None:
        t, p, t_ok, use = self._accept(t, p, valid)
        use &= t > self._t  # one sample per instant
        self._push(use, t, p)
        adv = use & self._init
        self._advance(adv, t)
        self._t = np.where(use, t, self._t)
        due = (self._n - self.min_samples) % self.every == 0
        rows = np.nonzero(use & (self._count >= self.min_samples) & (due | ~self._init))[0]
        if rows.size:
            self._refit(rows)

    def _push(self, use: np.ndarray, t: np.ndarray, p: np.ndarray) -> None:
        full = use & (self._count >= self.window)
        if full.any():
            self._bt[full] = np.roll(self._bt[full], -1, axis=1)
            self._bp[full] = np.roll(self._bp[full], -1, axis=1)
            self._kept[full] = np.roll(self._kept[full], -1, axis=1)
        rows = np.nonzero(use)[0]
        col = np.minimum(self._count[rows], self.window - 1)
        self._bt[rows, col] = t[rows]
        self._bp[rows, col] = p[rows]
        self._kept[rows, col] = True
        self._count += use
        self._n += use

    def _advance(self, adv: np.ndarray, t: np.ndarray) -> None:
        """Warm start: propagate the state of the trials ``adv`` to their new stamp."""
        rows = np.nonzero(adv)[0]
        if not rows.size:
            return
        dt = t[rows] - self._t[rows]
        n_sub = np.ceil(dt / self.max_step - 1e-9).astype(np.int64)
        h = dt / np.maximum(n_sub, 1)
        p, v = self._x[rows, :3], self._x[rows, 3:6]
        k = np.exp(self._x[rows, 6])
        z = np.zeros((rows.size, 3, 1))
        for i in range(int(n_sub.max())):
            hi = np.where(i < n_sub, h, 0.0)
            p, v, _, _ = rk4_sensitivity_step(p, v, z, z, hi, k, self.g)
        self._x[rows, :3], self._x[rows, 3:6] = p, v

    # -- the fit -------------------------------------------------------------------------
    def _times(self, rows: np.ndarray) -> np.ndarray:
        """Sample times ``(S, W)`` s relative to the newest stamp (<= 0; NaN = empty)."""
        st = self._bt[rows]
        if self.clock:
            rel, first, _ = capture_offsets(st)
        else:
            first = np.nanmin(st, axis=1)
            rel = st - first[:, None]
        return rel - (self._t[rows] - first)[:, None]

    def _refit(self, rows: np.ndarray) -> None:
        tau = self._times(rows)
        pm = self._bp[rows]
        fin = np.isfinite(tau)
        x = self._x[rows].copy()
        new = ~self._init[rows]
        if new.any():
            x[new] = self._initial(tau[new], pm[new], fin[new])
        kept = self._kept[rows] & fin
        # a new trial takes START_ITERATIONS more steps; the others stop after `iterations`
        for it in range(self.iterations + START_ITERATIONS * int(new.any())):
            r, jac = self._residuals(x, tau, fin)
            z2, sig2 = self._normalise(r - pm, kept, fin)
            kept = self._trim(z2, tau, fin)
            w = np.where(kept, np.minimum(1.0, self.huber / np.sqrt(np.maximum(z2, 1e-12))), 0.0)
            x_new, info_new = self._step(x, r - pm, jac, w / sig2[:, None])
            act = new | (it < self.iterations)
            x = np.where(act[:, None], x_new, x)
            if it == 0:
                info, keep_w, keep_k, keep_s = info_new, w, kept, sig2
            info = np.where(act[:, None, None], info_new, info)
            keep_w = np.where(act[:, None], w, keep_w)
            keep_k = np.where(act[:, None], kept, keep_k)
            keep_s = np.where(act, sig2, keep_s)
        w, kept, sig2 = keep_w, keep_k, keep_s
        cov = np.linalg.inv(info)
        kk = np.exp(x[:, 6])
        scale = np.ones((rows.size, 7))
        scale[:, 6] = kk
        self._x[rows] = x
        self._P[rows] = cov * scale[:, :, None] * scale[:, None, :]
        self._kept[rows] = kept
        self._sig2[rows] = sig2
        self._gated[rows] = np.sum(fin & ~(kept & (w > 1.0 / 3.0)), axis=1)
        self._init[rows] = True

    def _initial(self, tau: np.ndarray, pm: np.ndarray, fin: np.ndarray) -> np.ndarray:
        """g-known least-squares lines p = c0 + c1 tau − g e_z tau²/2 per axis: ``(S, 7)``."""
        w = fin.astype(float)
        tz = np.where(fin, tau, 0.0)
        y = np.where(fin[..., None], pm, 0.0)
        y[..., 2] += 0.5 * self.g * tz * tz
        s0, s1, s2 = w.sum(1), (w * tz).sum(1), (w * tz * tz).sum(1)
        b0, b1 = (w[..., None] * y).sum(1), (w[..., None] * tz[..., None] * y).sum(1)
        det = s0 * s2 - s1 * s1
        det = np.where(np.abs(det) > 0, det, 1.0)
        x = np.zeros((tau.shape[0], 7))
        x[:, :3] = (s2[:, None] * b0 - s1[:, None] * b1) / det[:, None]
        x[:, 3:6] = (s0[:, None] * b1 - s1[:, None] * b0) / det[:, None]
        x[:, 6] = np.log(self.k_prior)
        return x

    def _residuals(self, x: np.ndarray, tau: np.ndarray, fin: np.ndarray):
        """Model positions ``(S, W, 3)`` at ``tau`` and their Jacobian ``(S, W, 3, 7)`` w.r.t.
        (p, v, log k) at tau = 0.

        RK4 with sensitivities from the newest sample over equal steps of at most
        ``max_step`` (backwards, and forwards for the samples whose capture time the clock
        model puts after tau = 0), then cubic Hermite interpolation between those nodes at
        every sample (p with its derivative v, d p / d(v0, k) with d v / d(v0, k)): error
        O(h⁴), < 1e-8 m at 1/30 s steps for a tennis ball, at a cost set by the window's
        span instead of its sample count."""
        s_n, w_len = tau.shape
        k = np.exp(x[:, 6])
        t = np.where(fin, tau, 0.0)
        pos, sens = self._along(x, k, np.maximum(-t, 0.0), -1.0)
        if np.any(t > 0):
            f_pos, f_sens = self._along(x, k, np.maximum(t, 0.0), 1.0)
            later = (t > 0)[..., None]
            pos, sens = np.where(later, f_pos, pos), np.where(later[..., None], f_sens, sens)
        jac = np.zeros((s_n, w_len, 3, 7))
        jac[:, :, :, :3] = np.eye(3)
        jac[:, :, :, 3:6] = sens[..., :3]
        jac[:, :, :, 6] = sens[..., 3] * k[:, None, None]
        return pos, jac

    def _along(self, x: np.ndarray, k: np.ndarray, d: np.ndarray, sign: float):
        """Positions ``(S, W, 3)`` and d p / d(v0, k) ``(S, W, 3, 4)`` at ``d`` ``(S, W)`` s
        (>= 0) from tau = 0 in direction ``sign`` (-1 backwards, +1 forwards)."""
        s_n = x.shape[0]
        span = d.max(axis=1) if d.shape[1] else np.zeros(s_n)
        n_steps = np.maximum(np.ceil(span / self.max_step - 1e-9).astype(np.int64), 1)
        h = span / n_steps  # (S,) s per step
        p, v = x[:, :3].copy(), x[:, 3:6].copy()
        sp = np.zeros((s_n, 3, 4))
        sv = np.zeros((s_n, 3, 4))
        sv[:, :, :3] = np.eye(3)
        m_n = int(n_steps.max()) if s_n else 0
        node_p, node_v = np.empty((m_n + 1, s_n, 3)), np.empty((m_n + 1, s_n, 3))
        node_sp, node_sv = np.empty((m_n + 1, s_n, 3, 4)), np.empty((m_n + 1, s_n, 3, 4))
        node_p[0], node_v[0], node_sp[0], node_sv[0] = p, v, sp, sv
        for i in range(m_n):
            hi = np.where(i < n_steps, sign * h, 0.0)
            p, v, sp, sv = rk4_sensitivity_step(p, v, sp, sv, hi, k, self.g, True)
            node_p[i + 1], node_v[i + 1], node_sp[i + 1], node_sv[i + 1] = p, v, sp, sv
        u = d / np.where(h > 0, h, 1.0)[:, None]
        a = np.clip(np.floor(u).astype(np.int64), 0, (n_steps - 1)[:, None])  # (S, W)
        s = np.clip(u - a, 0.0, 1.0)
        rows = np.arange(s_n)[:, None]
        s2, s3 = s * s, s * s * s
        dt = sign * h[:, None]  # d t / d s along a segment
        h00, h10 = 2 * s3 - 3 * s2 + 1, (s3 - 2 * s2 + s) * dt
        h01, h11 = -2 * s3 + 3 * s2, (s3 - s2) * dt
        b = a + 1
        pos = (h00[..., None] * node_p[a, rows] + h10[..., None] * node_v[a, rows]
               + h01[..., None] * node_p[b, rows] + h11[..., None] * node_v[b, rows])
        c00, c10, c01, c11 = (c[..., None, None] for c in (h00, h10, h01, h11))
        sens = (c00 * node_sp[a, rows] + c10 * node_sv[a, rows]
                + c01 * node_sp[b, rows] + c11 * node_sv[b, rows])
        return pos, sens

    def _normalise(self, r: np.ndarray, kept: np.ndarray, fin: np.ndarray):
        """z² ``(S, W)`` and the noise variance ``(S,)`` m² (given, or robust from the later
        half of the kept samples)."""
        d2 = np.where(fin, np.sum(r * r, axis=-1), np.nan)
        if self.sigma is not None:
            sig2 = np.full(r.shape[0], self.sigma**2)
        else:
            rank = np.cumsum(kept, axis=1)
            late = kept & (rank > 0.5 * kept.sum(axis=1, keepdims=True))
            med = nan_quantile_rows(np.where(late, d2, np.nan), 0.5)
            # residuals of a 7-parameter fit are smaller than the noise: E|r|² = σ²(3n − 7)/n
            n_k = np.maximum(kept.sum(axis=1), 3)
            dof = (3.0 * n_k) / np.maximum(3.0 * n_k - 7.0, 1.0)
            sig2 = np.where(np.isfinite(med), dof * med / CHI2_3_MEDIAN, self.sigma_floor**2)
            sig2 = np.maximum(sig2, self.sigma_floor**2)
        return np.where(fin, d2 / sig2[:, None], 0.0), sig2

    def _trim(self, z2: np.ndarray, tau: np.ndarray, fin: np.ndarray) -> np.ndarray:
        """Kept samples ``(S, W)``: all finite ones but a leading release-phase run."""
        t_first = np.nanmin(np.where(fin, tau, np.nan), axis=1)
        cand = fin & (tau <= (t_first + self.trim_span)[:, None])
        rank = np.cumsum(fin, axis=1)
        cand &= rank <= (fin.sum(axis=1) - self.min_samples)[:, None]
        gain = np.where(cand, self.trim_z2 - np.minimum(z2, 1e6), 0.0)
        csum = np.cumsum(gain, axis=1)
        csum = np.where(cand, csum, np.inf)
        best = np.argmin(np.concatenate((np.zeros((z2.shape[0], 1)), csum), axis=1), axis=1)
        col = np.arange(z2.shape[1])[None, :]
        # a detected release phase ends where its residuals fall below the threshold; the
        # last in-hand samples are still off by less than that: drop trim_margin s more.
        cut = np.take_along_axis(np.where(fin, tau, -np.inf), np.maximum(best - 1, 0)[:, None],
                                 axis=1)[:, 0]
        cut = np.where(best > 0, cut + self.trim_margin, -np.inf)
        late = rank > (fin.sum(axis=1) - self.min_samples)[:, None]
        return fin & (col >= best[:, None]) & ((tau > cut[:, None]) | late)

    def _step(self, x: np.ndarray, r: np.ndarray, jac: np.ndarray, w: np.ndarray):
        """One damped Gauss–Newton step with the log-k prior: (new x ``(S, 7)``, information
        ``(S, 7, 7)`` at the new x's linearisation)."""
        jw = jac * w[..., None, None]
        info = np.einsum("swai,swaj->sij", jw, jac)
        grad = np.einsum("swai,swa->si", jw, r)
        lk = np.log(self.k_prior)
        info[:, 6, 6] += 1.0 / self.k_log_std**2
        grad[:, 6] += (x[:, 6] - lk) / self.k_log_std**2
        damp = info + 1e-9 * np.eye(7) * np.maximum(np.trace(info, axis1=1, axis2=2), 1.0)[
            :, None, None]
        dx = -np.linalg.solve(damp, grad[..., None])[..., 0]
        dx[:, 6] = np.clip(dx[:, 6], -0.7, 0.7)
        ok = np.all(np.isfinite(dx), axis=1)
        return np.where(ok[:, None], x + dx, x), info

    # -- prediction ----------------------------------------------------------------------
    def prediction(self) -> DragPrediction:
        f = self._path
        f._init = self._init.copy()
        f._t = np.where(self._init, self._t, 0.0)
        x = self._x.copy()
        x[:, 6] = np.exp(x[:, 6])
        f._x = np.where(self._init[:, None], x, 0.0)
        f._P = np.where(self._init[:, None, None], self._P, 0.0)
        return f.prediction()

    def noise_variance(self) -> tuple[np.ndarray, None]:
        """Measurement variance ``(N,)`` m² of the latest fit (dof not tracked: None)."""
        return self._sig2.copy(), None
