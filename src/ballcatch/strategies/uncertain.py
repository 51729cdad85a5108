"""Uncertainty-aware interception: catch where the ball most probably passes within reach.

Time-aware interception (:mod:`~ballcatch.strategies.interception`) commits every frame
to the best sample of the *mean* predicted path and so, under noise, its target jumps
along the path from frame to frame and the arm spends its joint speed chasing noise.
This strategy (registry name ``uncertain``) reads the estimator's covariance:

1. **Score = capture probability.** For every sample of the path where a catch is
   possible (the same slab window, IK of all four solutions, coarse then refined
   samples; :meth:`TimeAware._evaluate` gives the time margin m = t_ball - t - T_reach),
   the arm can absorb a perpendicular error up to rho = R + v_ref max(m, .) by arriving
   early and correcting at v_ref (R the capture radius). With the predicted position's
   covariance propagated to that instant, projected on the plane perpendicular to the
   predicted velocity (trace s2, :func:`~ballcatch.strategies.timing.perpendicular_variance`),
   the probability that the ball passes within rho is P = 1 - exp(-rho² / s2)
   (:func:`~ballcatch.strategies.timing.capture_probability`). The score is P plus
   ``1e-3`` x (margin - d_out / v_ref) (s): without noise every feasible sample has
   P = 1 and the largest margin wins (time-aware's choice); with nothing feasible
   P = 0 everywhere and the smallest deficit wins. Samples up to ``max_outside`` (m)
   beyond the reach sphere are pulled onto it (0.999 reach; d_out = how far out): their
   P is multiplied by the chance that the true path comes within R of the pulled point
   (the normal tail of the radial error), so a noisy mean path grazing the workspace
   is not a reason to hold.
2. **Anchor and hysteresis.** The error *along* the path only changes when the ball
   passes, not where. So once it has a target, the strategy keeps to the point of the
   new predicted path nearest its previous target (the *anchor*): the arm moves only
   as the path itself moves. It switches to the best-scoring sample only when that one's
   capture probability exceeds the anchored one's by more than ``switch`` (default 0.2):
   early, when every probability is small, the arm keeps heading to where the mass of
   likely catch points is; as the covariance shrinks the probabilities separate and it
   commits to the best (or leaves an anchor the arm can no longer reach in time).
3. **Moving early.** It moves whenever the chosen sample's deficit is under
   ``slack`` + ``kappa`` s_perp / v_ref (s): an infeasible-looking mean path is not a
   reason to hold while the prediction is uncertain (time-aware holds beyond a fixed
   0.2 s, and loses the time it then needs). Samples count as candidates up to
   ``max_outside`` + ``outside_sigmas`` radial sd beyond the reach sphere (an uncertain
   path far outside may still pass inside), and with ``coast`` a frame whose prediction
   has no candidate at all keeps the last goal (until its instant) instead of stopping
   the arm: on a bang-bang arm every frame held is lost for good, and early noisy fits
   leave the workspace for a frame or two.

``wait`` timing holds until the covariance test of
:mod:`~ballcatch.strategies.timing` passes (``stability="covariance"``, the default;
``"spread"`` is SPEC §6's 2 cm test), with the margin as the time to spare.
"""

from __future__ import annotations

import numpy as np

from ballcatch.estimation.base import Prediction
from ballcatch.estimation.stability import STABLE_THRESHOLD
from ballcatch.robot.arm import CYTON_DATA, ArmModel
from ballcatch.strategies.base import ArmState, Target, joint_goal_target
from ballcatch.strategies.interception import TimeAware
from ballcatch.strategies.posterior import (
    coefficient_samples,
    expected_goal,
    sample_goals,
    standard_draws,
)
from ballcatch.strategies.predictive import path_samples
from ballcatch.strategies.timing import (
    GAUSS_HERMITE,
    WaitGate,
    capture_probability,
    check_stability,
    perpendicular_and_arrival,
    perpendicular_variance,
)

#: Capture radius (m) the score assumes: the simulator's default (``sim.CAPTURE_RADIUS``).
CAPTURE_RADIUS = 0.01
#: Candidates outside the reach sphere are pulled in to (1 - INSET) x reach.
INSET = 1e-3
#: The normal tail Q(x) is approximated by 1 / (1 + exp(LOGISTIC x)) (error < 0.01).
LOGISTIC = 1.702
#: Weight of the margin (per s) beside the probability: breaks ties, never outweighs P.
MARGIN_TIE = 1e-3
#: Lateness scale (s) of the posterior goal's in-time probability (a logistic in L / scale).
POSTERIOR_SCALE = 0.02


class UncertainInterception(TimeAware):
    """Capture-probability interception with an anchored, hysteretic target (batched)."""

    target_kind = "joints"

    def __init__(self, timing: str = "at-once", *, samples: int = 32, refine: int = 24,
                 v_ref: float = CYTON_DATA["max_linear_speed_m_s"],
                 capture_radius: float = CAPTURE_RADIUS, switch: float = 0.2,
                 slack: float = 1.0, kappa: float = 3.0,
                 max_outside: float = 0.1, outside_sigmas: float = 1.0, coast: bool = True,
                 timing_error: bool = True, posterior_samples: int = 16,
                 horizon: float = 0.2, posterior_margin: float = 0.1,
                 stability: str = "covariance",
                 stable_threshold: float = STABLE_THRESHOLD, stable_window: int | None = None):
        super().__init__(timing, samples=samples, refine=refine, sigma_weight=0.0, v_ref=v_ref,
                         fallback="best-effort", slack=slack,
                         stable_threshold=stable_threshold, stable_window=stable_window)
        for name, v in (("capture_radius", capture_radius), ("kappa", kappa)):
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be >= 0, got {v!r}")
        if not (np.isfinite(switch) and 0 <= switch <= 1):
            raise ValueError(f"switch must be a probability in [0, 1], got {switch!r}")
        self.capture_radius, self.switch, self.kappa = capture_radius, switch, kappa
        if not (np.isfinite(max_outside) and max_outside >= 0):
            raise ValueError(f"max_outside must be >= 0 m, got {max_outside!r}")
        if not (np.isfinite(outside_sigmas) and outside_sigmas >= 0):
            raise ValueError(f"outside_sigmas must be >= 0, got {outside_sigmas!r}")
        self.max_outside, self.outside_sigmas, self.coast = max_outside, outside_sigmas, bool(coast)
        self.stability = check_stability(stability)
        if posterior_samples < 0 or posterior_samples % 2:
            raise ValueError(f"posterior_samples must be even and >= 0, got {posterior_samples!r}")
        for name, v in (("horizon", horizon), ("posterior_margin", posterior_margin)):
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be >= 0, got {v!r}")
        self.timing_error, self.posterior_samples = bool(timing_error), int(posterior_samples)
        self.horizon, self.posterior_margin = horizon, posterior_margin
        self._z = standard_draws(self.posterior_samples)

    def reset(self, n: int, arm: ArmModel, rate: float, ee0: np.ndarray, *,
              max_speed: np.ndarray | None = None) -> None:
        super().reset(n, arm, rate, ee0, max_speed=max_speed)
        self._gate = WaitGate(self.stability, n, rate, v_ref=self.v_ref,
                              stable_threshold=self.stable_threshold,
                              stable_window=self.stable_window)
        self._anchor = np.zeros((n, 3))
        self._has_anchor = np.zeros(n, dtype=bool)
        self._last_when = np.zeros(n)
        self._last_q = np.zeros((n, 3))

    def _candidates(self, tau: np.ndarray, c: np.ndarray, var: np.ndarray):
        """Path samples at ``tau`` ``(S, K)`` s of coefficients ``c`` ``(S, 3, 3)``, pulled
        into the workspace: ``pts`` ``(S, K, 3)`` m, ``d_out`` ``(S, K)`` m (how far the
        predicted path lies outside the reach sphere there), ``valid`` ``(S, K)``: above the
        floor and at most ``max_outside`` + ``outside_sigmas`` radial sd (sqrt(var / 2),
        ``var`` ``(S, K)`` m² the perpendicular variance) outside the sphere."""
        arm = self.arm
        t2 = tau[..., None]
        raw = c[:, None, :, 0] + t2 * (c[:, None, :, 1] + t2 * c[:, None, :, 2])
        rel = raw - np.array([0.0, 0.0, arm.L1])
        dist = np.sqrt(np.sum(rel * rel, axis=-1))
        inner = arm.reach * (1.0 - INSET)
        d_out = np.clip(dist - inner, 0.0, None)
        scale = np.where(dist > inner, inner / np.where(dist > 0, dist, 1.0), 1.0)
        pts = rel * scale[..., None] + np.array([0.0, 0.0, arm.L1])
        valid = (raw[..., 2] >= 0.0) & (
            d_out <= self.max_outside + self.outside_sigmas * np.sqrt(0.5 * var))
        return pts, d_out, valid

    def _score(self, prediction: Prediction, sel, q, t, tau, c):
        """Margin (s), capture probability, score, perpendicular variance (m²), IK ``(S,K,3)``
        and the candidate points ``(S, K, 3)`` at ``tau`` ``(S, K)``."""
        cov = None if prediction.cov is None else prediction.cov[sel]
        st = None
        if self.timing_error and cov is not None:
            var, st = perpendicular_and_arrival(prediction.coef[sel], cov, tau)
        else:
            var = perpendicular_variance(prediction.coef[sel], cov, tau)
        pts, d_out, valid = self._candidates(tau, c, var)
        margin, _, q_sol = self._evaluate(prediction, sel, q, t, tau, pts, valid)
        finite = np.isfinite(margin)
        m = np.where(finite, margin, 0.0)
        if st is not None:  # average over when the ball arrives
            prob = sum(w * capture_probability(self.capture_radius + self.v_ref * (m + z * st),
                                               var) for z, w in GAUSS_HERMITE)
        else:
            prob = capture_probability(self.capture_radius + self.v_ref * m, var)
        # A path predicted outside the sphere is caught only if it truly passes within R of
        # it: the radial error (sd sqrt(var / 2)) must exceed d_out - R (logistic tail).
        excess = d_out - self.capture_radius
        sd = np.sqrt(0.5 * var)
        with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
            tail = np.where(sd > 0, 1.0 / (1.0 + np.exp(np.clip(
                LOGISTIC * excess / np.where(sd > 0, sd, 1.0), -50, 50))), excess <= 0)
        prob = np.where(finite, np.where(d_out > 0, prob * tail, prob), 0.0)
        score = np.where(finite, prob + MARGIN_TIE * (m - d_out / self.v_ref), -np.inf)
        return margin, prob, score, var, q_sol, pts

    def _pick(self, prob, score, pts, anchor, has_anchor):
        """Per trial the sample to take ``(S,)``: the anchored one unless the best beats it."""
        idx = np.arange(score.shape[0])
        k_best = np.argmax(score, axis=1)
        d = pts - anchor[:, None, :]
        d2 = np.where(np.isfinite(score), np.sum(d * d, axis=-1), np.inf)
        k_near = np.argmin(d2, axis=1)
        p_near = prob[idx, k_near]
        stay = has_anchor & np.isfinite(d2[idx, k_near]) & (p_near > 0) & (
            prob[idx, k_best] - p_near <= self.switch)
        return np.where(stay, k_near, k_best), stay

    def target(self, prediction: Prediction, state: ArmState, t: float) -> Target:
        ok, sel, tau, _, _ = path_samples(prediction, self.arm, t, self._u)
        n, s_n = ok.size, sel.size
        idx = np.arange(s_n)
        q = state.q[sel]
        anchor, has_anchor = self._anchor[sel], self._has_anchor[sel]
        c = prediction.coef[sel]
        margin, prob, score, var, q_sol, pts = self._score(prediction, sel, q, t, tau, c)
        k0, _ = self._pick(prob, score, pts, anchor, has_anchor)
        # Refine around the chosen coarse sample, then pick again among all samples.
        k_last = tau.shape[1] - 1
        lo = tau[idx, np.maximum(k0 - 1, 0)]
        hi = tau[idx, np.minimum(k0 + 1, k_last)]
        tau2 = lo[:, None] + (hi - lo)[:, None] * self._u_fine
        more = self._score(prediction, sel, q, t, tau2, c)
        margin, prob, score, var, q_sol, pts = (np.concatenate([a, b], axis=1) for a, b in
                                                zip((margin, prob, score, var, q_sol, pts), more,
                                                    strict=True))
        tau = np.concatenate([tau, tau2], axis=1)
        k, _ = self._pick(prob, score, pts, anchor, has_anchor)
        m_k = margin[idx, k]
        allowed = self.slack + self.kappa * np.sqrt(var[idx, k]) / self.v_ref
        go_sel = np.isfinite(m_k) & (m_k >= -allowed)
        point, when, q_goal = np.zeros((n, 3)), np.zeros(n), np.array(state.q, dtype=float)
        has, spare = np.zeros(n, dtype=bool), np.zeros(n)
        point[sel] = pts[idx, k]
        when[sel] = tau[idx, k] + prediction.t_ref[sel]
        q_goal[sel] = q_sol[idx, k]
        if self.posterior_samples and prediction.cov is not None and s_n:
            ms = self.max_speed[sel]
            cs = coefficient_samples(c, prediction.cov[sel], self._z)
            g, w = sample_goals(self.arm, cs, prediction.t_ref[sel], q, ms, t, self._u)
            q_goal[sel] = expected_goal(q, q_sol[idx, k], g, w, ms, t, horizon=self.horizon,
                                        scale=POSTERIOR_SCALE, margin=self.posterior_margin)
        has[sel] = go_sel
        spare[sel] = np.where(np.isfinite(m_k), m_k, 0.0)
        if self.coast:  # no candidate this frame: keep heading for the last goal
            old = self._has_anchor & ~has & prediction.ok & (self._last_when > t)
            point = np.where(old[:, None], self._anchor, point)
            when = np.where(old, self._last_when, when)
            q_goal = np.where(old[:, None], self._last_q, q_goal)
            has = has | old
        self._anchor = np.where(has[:, None], point, self._anchor)
        self._last_when = np.where(has, when, self._last_when)
        self._last_q = np.where(has[:, None], q_goal, self._last_q)
        self._has_anchor |= has
        if self.timing == "wait":
            go = has & self._gate.update(prediction, point, when, has, spare)
        else:
            go = has
        return joint_goal_target(prediction, state, point, when, q_goal, has, go)
