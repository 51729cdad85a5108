"""Expected-value joint goals: steer by the posterior of the path, not its mean alone.

The interception strategies aim the arm at the joint configuration of one catch point
of the *mean* predicted path. Early, the path's posterior is wide (4 samples at 120 Hz
with 1 cm noise carry ~0.5 m/s of velocity error), and a bang-bang arm that runs to
the mean's joint goal may run its bottleneck joint the wrong way for most of the
likely paths. This module draws ``M`` paths from the estimator's coefficient
covariance (fixed standard-normal draws, antithetic, so the same for every trial and
batch == loop), finds for each the time-aware catch (largest time margin from the
arm's joints, all IK solutions, within the joint limits) and then chooses, among the
mean's goal and the samples' goals, the goal g whose one-step-ahead motion leaves the
arm most likely to be in time:

    score(g) = mean_j sigmoid(-L_j(g) / scale),
    L_j(g) = h + max_i |q*_ji - q_h,i(g)| / qdot_max,i - (t_j - t),
    q_h(g) = q + clip(g - q, ±qdot_max h),

the lateness (s) of path j after moving towards g for ``h`` s. The mean's goal is kept
unless another beats it by ``margin``; with zero covariance every sample is the mean
path and nothing changes.
"""

from __future__ import annotations

import numpy as np

from ballcatch.estimation.base import Prediction
from ballcatch.strategies.interception import reach_times
from ballcatch.strategies.predictive import path_samples


def standard_draws(m: int, seed: int = 15) -> np.ndarray:
    """``(m, 3 axes, 3)`` standard normals, antithetic pairs (m even)."""
    z = np.random.default_rng(seed).standard_normal((m // 2, 3, 3))
    return np.concatenate([z, -z], axis=0)


def coefficient_samples(coef: np.ndarray, cov: np.ndarray, z: np.ndarray) -> np.ndarray:
    """``(S, M, 3, 3)`` coefficient draws from N(coef, cov) per axis (``cov`` ``(S,3,3,3)``)."""
    w, v = np.linalg.eigh(0.5 * (cov + np.swapaxes(cov, -1, -2)))
    root = v * np.sqrt(np.clip(w, 0.0, None))[..., None, :]  # (S, 3, 3, 3)
    return coef[:, None] + np.einsum("saij,maj->smai", root, z)


def sample_goals(arm, coef_s, t_ref, q, max_speed, t, u):
    """Time-aware goal of every sampled path: joints ``(S, M, 3)``, ball time ``(S, M)``
    (inf where the path has no reachable-looking sample)."""
    s_n, m_n = coef_s.shape[:2]
    flat = Prediction(coef=coef_s.reshape(s_n * m_n, 3, 3), t_ref=np.repeat(t_ref, m_n),
                      ok=np.ones(s_n * m_n, dtype=bool))
    ok, sel, tau, (px, py, pz), valid = path_samples(flat, arm, t, u)
    qq = np.repeat(q, m_n, axis=0)[sel]
    ms = np.repeat(max_speed, m_n, axis=0)[sel]
    t_reach, q_sol = reach_times(arm, np.stack((px, py, pz), axis=-1), qq, ms)
    t_reach = np.where(valid, t_reach, np.inf)
    t_ball = tau + flat.t_ref[sel, None]
    margin = (t_ball - t) - t_reach
    k = np.argmax(margin, axis=1)
    i = np.arange(sel.size)
    goal = np.zeros((s_n * m_n, 3))
    when = np.full(s_n * m_n, np.inf)
    good = np.isfinite(margin[i, k])
    goal[sel] = q_sol[i, k]
    when[sel] = np.where(good, t_ball[i, k], np.inf)
    return goal.reshape(s_n, m_n, 3), when.reshape(s_n, m_n)


def expected_goal(q, q_mean, goals, when, max_speed, t, *, horizon, scale, margin):
    """``(S, 3)``: the candidate goal (mean's first, then the samples') most likely in time.
    ``goals`` ``(S, M, 3)`` and ``when`` ``(S, M)`` from :func:`sample_goals` (inf: no catch
    on that path; it counts as late for every candidate)."""
    # A sampled path with no catch offers no goal of its own: it stands in as the mean's.
    own = np.where(np.isfinite(when)[..., None], goals, q_mean[:, None])
    cand = np.concatenate([q_mean[:, None], own], axis=1)  # (S, C, 3)
    ms = max_speed[:, None]
    q_h = q[:, None] + np.clip(cand - q[:, None], -ms * horizon, ms * horizon)  # (S, C, 3)
    rem = np.max(np.abs(goals[:, None] - q_h[:, :, None]) / max_speed[:, None, None], axis=-1)
    late = horizon + rem - (when[:, None] - t)  # (S, C, M)
    with np.errstate(over="ignore"):
        p = np.where(np.isfinite(late), 1.0 / (1.0 + np.exp(np.clip(late / scale, -50, 50))), 0.0)
    score = p.mean(axis=-1)  # (S, C)
    best = np.argmax(score, axis=1)
    i = np.arange(q.shape[0])
    take = score[i, best] > score[:, 0] + margin
    return np.where(take[:, None], cand[i, best], q_mean)
