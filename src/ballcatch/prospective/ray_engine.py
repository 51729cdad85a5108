"""Shard a batched, element-independent function over Ray tasks (Ray imported only here, lazily).

Install with ``pip install 'ballcatch[ray]'``.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

import numpy as np


def _import_ray():
    try:
        import ray
    except ImportError:  # pragma: no cover - exercised only without the extra
        raise ValueError("the ray engine needs Ray: pip install 'ballcatch[ray]'") from None
    return ray


def map_shards(
    func: Callable[..., Any],
    alpha: np.ndarray,
    beta: np.ndarray,
    extra: tuple,
    *,
    address: str | None = None,
    shards: int | None = None,
) -> tuple[list[Any], int]:
    """Call ``func(alpha[s], beta[s], *extra)`` for contiguous shards ``s`` of the rows on Ray.

    Returns (the results in shard order, the number of shards). An already
    initialised Ray (e.g. a test's ``ray.init``) is used as is and left running;
    otherwise ``ray.init(address=address)`` (None: a new local instance without
    dashboard) is called and shut down at the end.
    """
    ray = _import_ray()
    started = False
    if not ray.is_initialized():
        kwargs: dict[str, Any] = {"logging_level": logging.ERROR, "log_to_driver": False}
        if address is None:
            kwargs["include_dashboard"] = False
        try:
            ray.init(address=address, **kwargs)
        except (ConnectionError, RuntimeError, ValueError) as exc:
            raise ValueError(
                f"cannot start or reach Ray at {address or 'a local instance'}: {exc}"
            ) from None
        started = True
    try:
        if shards is None:
            shards = max(1, int(ray.cluster_resources().get("CPU", 1)))
        bounds = np.linspace(0, len(alpha), min(shards, max(1, len(alpha))) + 1).astype(int)
        task = ray.remote(func)
        extra_refs = [ray.put(e) if isinstance(e, np.ndarray) else e for e in extra]
        refs = [
            task.remote(alpha[lo:hi], beta[lo:hi], *extra_refs)
            for lo, hi in zip(bounds[:-1], bounds[1:], strict=True)
        ]
        return list(ray.get(refs)), len(refs)
    finally:
        if started:
            ray.shutdown()
