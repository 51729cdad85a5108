"""Counter-based random numbers: reproducible per (seed, counter), batch-independent.

A trial's noise for frame ``k`` is a pure function of ``(trial seed, k, stream)``,
so a trial simulated alone or inside a batch of 100 000 sees the very same
numbers, and any trial can be re-run by itself from its recorded seed. The
generator is SplitMix64 (Steele, Lea & Flood 2014) used as a hash; normals come
from the Box–Muller transform. Arrays are ``uint64``; arithmetic wraps mod 2^64.
"""

from __future__ import annotations

import numpy as np

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_TWO_PI = 2.0 * np.pi


def mix64(x: np.ndarray) -> np.ndarray:
    """SplitMix64 finaliser of ``x`` (any shape, cast to uint64)."""
    z = np.asarray(x, dtype=np.uint64) + _GOLDEN
    z = (z ^ (z >> np.uint64(30))) * _M1
    z = (z ^ (z >> np.uint64(27))) * _M2
    return z ^ (z >> np.uint64(31))


def derive_seed(*keys: int | np.ndarray) -> np.ndarray:
    """A 64-bit seed from a sequence of integer keys (e.g. study seed, cell, throw)."""
    with np.errstate(over="ignore"):
        h = np.zeros(np.broadcast(*[np.asarray(k) for k in keys]).shape, dtype=np.uint64)
        for k in keys:
            h = mix64(h ^ mix64(np.asarray(k, dtype=np.int64).astype(np.uint64)))
    return h


def uniform(seed: np.ndarray, counter: np.ndarray | int, stream: int) -> np.ndarray:
    """Uniform numbers in (0, 1), shape of ``broadcast(seed, counter)``."""
    with np.errstate(over="ignore"):
        c = np.asarray(counter, dtype=np.int64).astype(np.uint64)
        z = mix64(np.asarray(seed, dtype=np.uint64) ^ mix64(c * np.uint64(8) + np.uint64(stream)))
    return ((z >> np.uint64(11)).astype(np.float64) + 0.5) * (1.0 / 9007199254740992.0)


def normal(seed: np.ndarray, counter: np.ndarray | int, stream: int) -> np.ndarray:
    """Standard normal numbers (Box–Muller), shape of ``broadcast(seed, counter)``.

    Uses streams ``stream`` and ``stream + 1`` of :func:`uniform`; give distinct
    even stream numbers to independent variables.
    """
    u1 = uniform(seed, counter, stream)
    u2 = uniform(seed, counter, stream + 1)
    return np.sqrt(-2.0 * np.log(u1)) * np.cos(_TWO_PI * u2)
