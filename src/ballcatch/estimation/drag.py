"""A drag-aware extended Kalman filter on (p, v[, k]) (SPEC §2, §6 extensions).

State per trial: position p (m), velocity v (m/s), world frame, and — with
``estimate_k`` — the drag constant k (1/m) of :mod:`ballcatch.throws.drag`:

    p' = v,   v' = -g e_z - k |v| v,   k' = 0 (+ optional random walk)

Time update: the state is integrated with RK4 (steps <= ``max_step``); the
covariance with the transition Phi = d x(t + h) / d x(t), integrated with the
same RK4 stages from the variational equation Phi' = A Phi, where

    d v'/d v = -k (|v| I + v vᵀ/|v|),   d v'/d k = -|v| v,

plus white-acceleration process noise ``process_noise`` (m²/s³) per axis and
``k_noise`` (1/m² per s) on k. Measurement update: the standard EKF update
with H = [I 0], R = r I, S = H P Hᵀ + R (3 x 3, inverted by cofactors).

Start: like :class:`~ballcatch.estimation.kalman.KalmanFilter`, from the
g-known least-squares fit of the first ``min_samples`` samples (state and its
covariance; r from ``sigma`` or from the fit residuals), with the lines fitted
to p - a_d tau²/2, a_d the drag acceleration at the fitted velocity (nearly
constant over the few start samples), so the start is not biased by drag.
k starts at the ball preset's value with standard deviation ``k_std``
(default: 100 % of it) when estimated; else it is fixed at the preset's value.

Prediction. The dragged path is not a parabola, but the strategies read a
:class:`~ballcatch.estimation.base.Prediction` polynomial. So the filter
propagates its state forward every ``path_step`` s (0.05, RK4) and fits, per axis,
a *quadratic* by least squares to the propagated positions over a window of
the future path, at most ``horizon`` s (1.5) ahead:

* default (``window_y=None``), frame-invariant: the future times at which the
  ball is at most ``drop`` m (1.0) below its current height (height = the
  filter's z, i.e. along −gravity). The window is defined on the ball's own
  path, so translating or rotating the data (with gravity) moves the
  prediction rigidly with it (tested to 1e-6 m).
* ``window_y=(LO, HI)`` (m), the robot-frame window of the study's geometry:
  the future times at which the predicted y is in [LO, HI] (e.g. [-1, 1],
  which covers the workspace slab |y| <= 0.583 m with margin) and z >= 0.
  This depends on where the data's origin is (a +2 m shift in y moved
  predictions by up to 2 cm for a tennis ball, 12 cm for foam).

If the window holds fewer than 3 samples (the ball has passed, or never
comes), the next ``fallback`` s (0.6) are fitted instead. ``t_ref`` is the
middle of the window. The covariance of the
coefficients maps the state covariance through the fit and the path's
sensitivity d p(t_j) / d x (integrated along the path), per axis. The exact
propagated path is kept in :class:`DragPrediction` with ``keep_path``.

``gate=`` gates each measurement on d² = eᵀ S⁻¹ e (see
:mod:`~ballcatch.estimation.gating`). Cost: the prediction integrates up to
``horizon / path_step`` steps per call — about 30 µs per trial per frame in a
big batch, a few ms for a single trial (docs/estimation.md).
"""

from __future__ import annotations

import math

import numpy as np

from ballcatch.estimation.base import SampleCounters
from ballcatch.estimation.drag_dynamics import (  # noqa: F401 (re-exported)
    DragPrediction,
    _inv3_sym,
    rk4_sensitivity_step,
)
from ballcatch.estimation.gating import (
    RESTART_AFTER,
    GateThreshold,
    RestartOnStreak,
    gate_probability,
    restart_count,
)
from ballcatch.estimation.initial_fit import PowerSums, solve_hankel3
from ballcatch.estimation.kalman import PROCESS_NOISE, SIGMA_FLOOR
from ballcatch.throws.drag import BALLS, DragModel, drag_model
from ballcatch.throws.projectile import G

#: Prediction defaults (see the module docstring).
WINDOW_Y = (-1.0, 1.0)  # the study's robot-frame window (opt-in)
DROP = 1.0
HORIZON = 1.5
FALLBACK = 0.6
PATH_STEP = 0.05
MAX_STEP = 1.0 / 60.0


class DragFilter(SampleCounters, RestartOnStreak):
    """Batched EKF with quadratic drag; prediction as a local quadratic (module docstring).

    ``ball``: preset name or :class:`DragModel` giving k (fixed, or the prior
    mean with ``estimate_k``); ``k`` (1/m) overrides the ball's k.
    ``k_std`` (1/m): prior std of k (default: k).
    ``sigma`` (m) or None (estimated at the start). ``process_noise`` (m²/s³),
    ``k_noise`` (1/m² per s). ``min_samples`` of the start fit. ``max_step``
    (s): longest RK4 step of the time update. ``window_y`` (m) or None and
    ``drop`` (m), ``horizon`` (s),
    ``fallback`` (s), ``path_step`` (s): the prediction window and its
    sampling. ``keep_path``: store the propagated path in the prediction.
    ``gate``: chi-square gate probability (True = 0.9999, None = off).
    """

    def __init__(self, ball: str | DragModel = "tennis", *, estimate_k: bool = False,
                 k_std: float | None = None, sigma: float | None = None,
                 process_noise: float = PROCESS_NOISE, k_noise: float = 0.0, min_samples: int = 4,
                 sigma_floor: float = SIGMA_FLOOR, max_step: float = MAX_STEP,
                 window_y: tuple[float, float] | None = None, drop: float = DROP,
                 horizon: float = HORIZON, k: float | None = None,
                 fallback: float = FALLBACK, path_step: float = PATH_STEP, keep_path: bool = False,
                 gate: float | bool | None = None, g: float = G,
                 restart_after: int | None = RESTART_AFTER):
        self.model = drag_model(ball)
        if k is not None and not (np.isfinite(k) and k >= 0):
            raise ValueError(f"k must be a drag constant >= 0 1/m, got {k!r}")
        k0 = self.model.k if k is None else float(k)
        if sigma is not None and not (np.isfinite(sigma) and sigma > 0):
            raise ValueError(f"sigma must be a positive number of metres or None, got {sigma!r}")
        if k_std is not None and not (np.isfinite(k_std) and k_std > 0):
            raise ValueError(f"k_std must be > 0 1/m, got {k_std!r}")
        for name, val in (("process_noise", process_noise), ("k_noise", k_noise)):
            if not (np.isfinite(val) and val >= 0):
                raise ValueError(f"{name} must be >= 0, got {val!r}")
        for name, val in (("max_step", max_step), ("horizon", horizon), ("fallback", fallback),
                          ("path_step", path_step), ("sigma_floor", sigma_floor),
                          ("drop", drop)):
            if not (np.isfinite(val) and val > 0):
                raise ValueError(f"{name} must be > 0, got {val!r}")
        if window_y is not None and not (len(window_y) == 2 and window_y[0] < window_y[1]):
            raise ValueError(f"window_y must be (LO, HI) with LO < HI in m, got {window_y!r}")
        if min_samples < (2 if sigma is not None else 3):
            raise ValueError(f"min_samples too small: {min_samples!r} (2 with sigma, else 3)")
        self.k0 = k0
        self.estimate_k = estimate_k
        self.k_std = k0 if k_std is None else float(k_std)
        if estimate_k and not self.k_std > 0:
            raise ValueError("estimating k needs k_std > 0 (the preset's k is 0)")
        self.sigma = sigma
        self.q = float(process_noise)
        self.q_k = float(k_noise)
        self.min_samples = int(min_samples)
        self.sigma_floor = float(sigma_floor)
        self.max_step = float(max_step)
        self.window_y = None if window_y is None else (float(window_y[0]), float(window_y[1]))
        self.drop = float(drop)
        self.horizon = float(horizon)
        self.fallback = float(fallback)
        self.path_step = float(path_step)
        self.keep_path = keep_path
        self.g = g
        p = gate_probability(gate)
        self.gate = None if p is None else GateThreshold(p)
        self.restart_after = restart_count(restart_after)
        self.dim = 7 if estimate_k else 6
        preset = next((name for name, m in BALLS.items() if m == self.model), "custom")
        if k is not None:
            preset = "custom"
        self.name = ("ekf-drag-k" if estimate_k else "ekf-drag") + (
            "" if preset == "tennis" else f"-{preset}") + (
            "" if self.min_samples == 4 else f"-s{self.min_samples}") + (
            "+gate" if self.gate is not None else "")
        self.reset(1)

    # -- state ---------------------------------------------------------------------------
    def reset(self, n: int) -> None:
        self._sums = PowerSums(n)
        self._init = np.zeros(n, dtype=bool)
        self._t = np.zeros(n)
        self._x = np.zeros((n, self.dim))
        self._P = np.zeros((n, self.dim, self.dim))
        self._r = np.zeros(n)
        self._r_dof = np.zeros(n)
        self._reset_counters(n)
        self._init_streak(n, self.restart_after if self.gate is not None else None)

    def forget(self, mask: np.ndarray) -> None:
        """Drop every sample of the trials where ``mask`` ``(N,)`` (they start afresh)."""
        self._sums.forget(mask)
        self._init[mask] = False
        self._n[mask] = 0

    @property
    def k(self) -> np.ndarray:
        """``(N,)`` current drag constant (1/m)."""
        return self._x[:, 6].copy() if self.estimate_k else np.full(self._t.size, self.k0)

    @property
    def state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(t ``(N,)`` s, x ``(N, d)``, P ``(N, d, d)``): the filter state (copies)."""
        return self._t.copy(), self._x.copy(), self._P.copy()

    def noise_variance(self) -> tuple[np.ndarray, np.ndarray | None]:
        """Measurement variance r ``(N,)`` m² and its dof ``(N,)`` (None when sigma is given)."""
        return self._r, (None if self.sigma is not None else self._r_dof)

    def _kvec(self, x: np.ndarray) -> np.ndarray:
        return x[:, 6] if self.estimate_k else np.full(x.shape[0], self.k0)

    def _step(self, x: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """State after ``h`` ``(N,)`` s and the transition Phi = d x(t+h) / d x(t) ``(N, d, d)``."""
        n, d = x.shape
        m = d - 3
        sp = np.zeros((n, 3, m))
        sv = np.zeros((n, 3, m))
        sv[:, :, :3] = np.eye(3)
        p1, v1, sp, sv = rk4_sensitivity_step(x[:, :3], x[:, 3:6], sp, sv, h, self._kvec(x),
                                              self.g, d == 7)
        x1 = x.copy()
        x1[:, :3], x1[:, 3:6] = p1, v1
        phi = np.zeros((n, d, d))
        phi[:, :3, :3] = np.eye(3)
        phi[:, :3, 3:], phi[:, 3:6, 3:] = sp, sv
        if d == 7:
            phi[:, 6, 6] = 1.0
        return x1, phi

    def _process_noise(self, h: np.ndarray) -> np.ndarray:
        n, d = h.size, self.dim
        Q = np.zeros((n, d, d))
        idx = np.arange(3)
        Q[:, idx, idx] = (self.q * h**3 / 3.0)[:, None]
        Q[:, idx, idx + 3] = Q[:, idx + 3, idx] = (0.5 * self.q * h * h)[:, None]
        Q[:, idx + 3, idx + 3] = (self.q * h)[:, None]
        if d == 7:
            Q[:, 6, 6] = self.q_k * h
        return Q

    def _time_update(self, adv: np.ndarray, t: np.ndarray) -> None:
        dt = np.where(adv, t - self._t, 0.0)
        n_sub = np.where(adv, np.ceil(dt / self.max_step - 1e-9), 0).astype(np.int64)
        h = dt / np.maximum(n_sub, 1)
        x, P = self._x, self._P
        for i in range(int(n_sub.max()) if n_sub.size else 0):
            act = i < n_sub
            x1, phi = self._step(x, h)
            P1 = phi @ P @ np.swapaxes(phi, -1, -2) + self._process_noise(h)
            x = np.where(act[:, None], x1, x)
            P = np.where(act[:, None, None], P1, P)
        self._x, self._P = x, P
        self._t = np.where(adv, t, self._t)

    # -- update --------------------------------------------------------------------------
    def update(self, t: np.ndarray, p: np.ndarray, valid: np.ndarray) -> None:
        t, p, t_ok, use = self._accept(t, p, valid)
        self._time_update(self._init & t_ok, t)
        rec = use & self._init
        gated = np.zeros_like(use)
        e = np.zeros((use.size, 3))
        if rec.any():
            x, P = self._x, self._P
            e = np.where(rec[:, None], p - x[:, :3], 0.0)
            S = P[:, :3, :3] + self._r[:, None, None] * np.eye(3)
            S_inv = _inv3_sym(np.where(rec[:, None, None], S, np.eye(3)))
            if self.gate is not None:
                d2 = np.einsum("ni,nij,nj->n", e, S_inv, e)
                gated = rec & (d2 > self.gate(self.noise_variance()[1]))
                self._gated += gated
                rec &= ~gated
                use &= ~gated
            K = P[:, :, :3] @ S_inv  # (N, d, 3)
            x1 = x + np.sum(K * e[:, None, :], axis=-1)
            if self.estimate_k:
                x1[:, 6] = np.maximum(x1[:, 6], 0.0)
            P1 = P - K @ P[:, :3, :]
            P1 = 0.5 * (P1 + np.swapaxes(P1, -1, -2))
            self._x = np.where(rec[:, None], x1, x)
            self._P = np.where(rec[:, None, None], P1, P)
        self._start_phase(use, gated, t, p, e)

    def _start(self, ready: np.ndarray, t: np.ndarray) -> None:
        fit = self._sums.fit(g_known=True, g=self.g)
        ready &= fit.ok
        n = ready.size
        gz = np.array([0.0, 0.0, self.g])
        tau = (t - fit.t0)[:, None]
        c0, c1 = fit.theta[..., 0], fit.theta[..., 1]
        if self.sigma is not None:
            r, dof = np.full(n, self.sigma**2), np.zeros(n)
        else:
            r, dof = fit.pooled_variance(self.sigma_floor**2), fit.dof.sum(axis=1)
        i00, i01, i11 = fit.inv[..., 0, 0], fit.inv[..., 0, 1], fit.inv[..., 1, 1]
        # Drag correction: over the short start window the drag acceleration a_d (at the
        # fitted velocity, k = the preset's) is nearly constant; fitting the lines to
        # p - a_d tau²/2 instead shifts them by -a_d/2 (AᵀA)⁻¹ (sum tau², sum tau³).
        v_hat = c1 - tau * gz
        a_d = -self.k0 * np.sqrt(np.sum(v_hat * v_hat, axis=1, keepdims=True)) * v_hat
        s2, s3 = self._sums.s[2][:, None], self._sums.s[3][:, None]
        c0 = c0 - 0.5 * a_d * (i00 * s2 + i01 * s3)
        c1 = c1 - 0.5 * a_d * (i01 * s2 + i11 * s3)
        acc = a_d - gz
        rr = r[:, None]
        x = np.zeros((n, self.dim))
        x[:, :3] = c0 + c1 * tau + (0.5 * tau * tau) * acc
        x[:, 3:6] = c1 + tau * acc
        P = np.zeros((n, self.dim, self.dim))
        idx = np.arange(3)
        P[:, idx, idx] = rr * (i00 + 2.0 * tau * i01 + tau * tau * i11)
        P[:, idx, idx + 3] = P[:, idx + 3, idx] = rr * (i01 + tau * i11)
        P[:, idx + 3, idx + 3] = rr * i11
        if self.estimate_k:
            x[:, 6] = self.k0
            P[:, 6, 6] = self.k_std**2
        self._x = np.where(ready[:, None], x, self._x)
        self._P = np.where(ready[:, None, None], P, self._P)
        self._r = np.where(ready, r, self._r)
        self._r_dof = np.where(ready, dof, self._r_dof)
        self._t = np.where(ready, t, self._t)
        self._init |= ready

    # -- prediction ----------------------------------------------------------------------
    def prediction(self) -> DragPrediction:
        n = self._t.size
        coef = np.zeros((n, 3, 3))
        cov = np.zeros((n, 3, 3, 3))
        t_ref = np.zeros(n)
        window = np.zeros((n, 2))
        ok = self._init.copy()
        sel = np.nonzero(ok)[0]
        path = None
        if sel.size:
            c, C, tr, win, ok_s, path = self._fit_path(self._x[sel])
            P = self._P[sel]
            cov_s = C @ P[:, None] @ np.swapaxes(C, -1, -2)  # (S, 3, 3, 3)
            ok[sel] = ok_s
            m = ok_s[:, None, None]
            coef[sel] = np.where(m, c, 0.0)
            cov[sel] = np.where(m[..., None], cov_s, 0.0)
            t_ref[sel] = np.where(ok_s, self._t[sel] + tr, 0.0)
            window[sel] = np.where(ok_s[:, None], self._t[sel, None] + win, 0.0)
        extra = {}
        if self.keep_path:
            j = int(math.ceil(self.horizon / self.path_step - 1e-9)) + 1
            pt, pp, pv = np.zeros((n, j)), np.zeros((n, j, 3)), np.zeros((n, j, 3))
            if path is not None:
                pt[sel] = self._t[sel, None] + path[0]
                pp[sel], pv[sel] = path[1], path[2]
            extra = {"path_t": pt, "path_p": pp, "path_v": pv}
        return DragPrediction(coef=coef, t_ref=t_ref, ok=ok, cov=cov, k=self.k, window=window,
                              **extra)

    def _fit_path(self, x: np.ndarray):
        """Quadratic fit of the propagated paths of states ``x`` ``(S, d)`` (times relative to now).

        Returns coefficients ``(S, 3, 3)`` about ``t_ref`` (relative), their
        Jacobian w.r.t. the state ``(S, 3, 3, d)``, ``t_ref`` ``(S,)``, the window
        ``(S, 2)``, ``ok`` ``(S,)`` and the kept path (or None). The main window
        first; trials where it holds < 3 samples are redone on the fallback.
        """
        (g_sum, r_sum, j_sum, lo, hi), path = self._propagate(x, fallback=False)
        redo = np.nonzero(g_sum[0] < 3)[0]
        if redo.size:
            (g_fb, r_fb, j_fb, lo_fb, hi_fb), _ = self._propagate(x[redo], fallback=True)
            g_sum[:, redo], r_sum[:, redo], j_sum[:, redo] = g_fb, r_fb, j_fb
            lo[redo], hi[redo] = lo_fb, hi_fb
        s_n, d = x.shape[0], self.dim
        zero = np.zeros(s_n)
        _, _, _, inv, ok = solve_hankel3(g_sum[0], g_sum[1], g_sum[2], g_sum[3], g_sum[4],
                                         zero, zero, zero)
        ok &= g_sum[0] >= 3
        # Coefficients about tau' = 0 (now): inv (S, 3, 3) times the moment sums.
        rm = np.moveaxis(r_sum, 0, -1)  # (S, 3 axes, 3 powers)
        c_now = np.sum(inv[:, None, :, :] * rm[:, :, None, :], axis=-1)  # (S, 3, 3)
        jm = np.moveaxis(j_sum, 0, -1)  # (S, 3 axes, m, 3 powers)
        dc_v = np.sum(inv[:, None, :, None, :] * jm[:, :, None, :, :], axis=-1)  # (S, 3, 3, m)
        dc_now = np.zeros((s_n, 3, 3, d))
        dc_now[:, :, :, 3:] = dc_v
        dc_now[:, np.arange(3), 0, np.arange(3)] = 1.0  # a position offset shifts c0 only
        # The middle of the window, on a 2^-20 s grid: added to a time near 1.7e9 s (a
        # multiple of 2^-22) it stays exact, so predictions do not depend on the clock.
        t_ref = np.where(ok, np.round(0.5 * (lo + hi) * 2.0**20) / 2.0**20, 0.0)
        # Re-centre at t_ref: c0 += c1 dd + c2 dd², c1 += 2 c2 dd.
        dd = t_ref[:, None]
        c = c_now.copy()
        c[..., 0] = c_now[..., 0] + dd * (c_now[..., 1] + dd * c_now[..., 2])
        c[..., 1] = c_now[..., 1] + 2.0 * dd * c_now[..., 2]
        dc = dc_now.copy()
        ddd = dd[..., None]
        dc[:, :, 0] = dc_now[:, :, 0] + ddd * (dc_now[:, :, 1] + ddd * dc_now[:, :, 2])
        dc[:, :, 1] = dc_now[:, :, 1] + 2.0 * ddd * dc_now[:, :, 2]
        win = np.stack((np.where(ok, lo, 0.0), np.where(ok, hi, 0.0)), axis=-1)
        return c, dc, t_ref, win, ok, path

    def _propagate(self, x: np.ndarray, fallback: bool):
        """Propagate states ``x`` ``(S, d)`` every ``path_step`` and accumulate the window's sums.

        Window: ``fallback`` False -> at most ``drop`` below the current
        height (or y in ``window_y`` and z >= 0) within the horizon; True ->
        the next ``fallback`` s. Returns the sums over the
        window — powers of tau ``(5, S)``, position moments ``(3 powers, S, 3
        axes)``, sensitivity moments ``(3 powers, S, 3 axes, m)`` — its first and
        last times ``(S,)`` each, and the kept path (or None). Sensitivities:
        only d p / d (v[, k]) evolve (d p / d p = I); m = 3 or 4 columns.
        """
        s_n = x.shape[0]
        m = self.dim - 3  # sensitivity columns: v (3) [+ k]
        h = self.path_step
        n_steps = int(math.ceil((self.fallback if fallback else self.horizon) / h - 1e-9))
        k = self._kvec(x)
        p, v = x[:, :3].copy(), x[:, 3:6].copy()
        sp = np.zeros((s_n, 3, m))
        sv = np.zeros((s_n, 3, m))
        sv[:, :, :3] = np.eye(3)
        robot = self.window_y is not None
        y_lo, y_hi = self.window_y if robot else (0.0, 0.0)
        z_lo = x[:, 2] - self.drop
        g_sum = np.zeros((5, s_n))
        r_sum = np.zeros((3, s_n, 3))  # [power, trial, axis]
        j_sum = np.zeros((3, s_n, 3, m))  # [power, trial, axis, column]
        t_lo = np.full(s_n, np.inf)
        t_hi = np.full(s_n, -np.inf)
        keep = self.keep_path and not fallback
        path_p = np.zeros((s_n, n_steps + 1, 3) if keep else (0, 0, 3))
        path_v = np.zeros_like(path_p)
        powers = (np.arange(n_steps + 1) * h)[:, None] ** np.arange(5)  # (J, 5)
        for j in range(n_steps + 1):
            tau = j * h
            if fallback:
                w = np.ones(s_n, dtype=bool)
            elif robot:
                w = (p[:, 1] >= y_lo) & (p[:, 1] <= y_hi) & (p[:, 2] >= 0.0)
            else:
                w = p[:, 2] >= z_lo
            wk = powers[j][:, None] * w  # (5, S): w tau**k
            g_sum += wk
            r_sum += wk[:3, :, None] * p
            j_sum += wk[:3, :, None, None] * sp
            t_lo = np.where(w, np.minimum(t_lo, tau), t_lo)
            t_hi = np.where(w, tau, t_hi)
            if keep:
                path_p[:, j], path_v[:, j] = p, v
            if j == n_steps:
                break
            if not keep and not fallback:
                vy, vz = v[:, 1], v[:, 2]
                if robot:
                    passed = (((p[:, 1] < y_lo) & (vy <= 0)) | ((p[:, 1] > y_hi) & (vy >= 0))
                              | ((p[:, 2] < 0) & (vz <= 0)))
                else:
                    passed = (p[:, 2] < z_lo) & (vz <= 0)
                if passed.all():
                    break
            p, v, sp, sv = rk4_sensitivity_step(p, v, sp, sv, h, k, self.g, m == 4)
        path = (np.arange(n_steps + 1) * h, path_p, path_v) if keep else None
        return (g_sum, r_sum, j_sum, t_lo, t_hi), path
