"""Engines that run a study's group tasks: in-process / worker processes, or a Ray cluster.

An engine calls ``on_done(task, results)`` in the calling process as each
:class:`~ballcatch.study.execute.GroupTask` finishes (in any order), so the
caller saves finished cells as they complete. Results do not depend on the
engine: every task is a pure function of its inputs.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from ballcatch.study.engines.local import LocalEngine
from ballcatch.study.execute import GroupTask

OnDone = Callable[[GroupTask, list], None]


class Engine(Protocol):
    name: str

    def run(self, tasks: list[GroupTask], on_done: OnDone) -> None:
        """Run every task; call ``on_done`` for each as it finishes."""


def _ray_engine(**kw) -> Engine:
    from ballcatch.study.engines.ray_engine import RayEngine  # imports ray lazily itself

    return RayEngine(address=kw.get("address"), num_cpus=kw.get("workers") or 2)


def _local_engine(**kw) -> Engine:
    if kw.get("address"):
        raise ValueError("--address is only for --engine ray")
    return LocalEngine(workers=kw.get("workers") or 2)


#: Engine factories by name (keyword arguments: ``workers``, ``address``).
ENGINES: dict[str, Callable[..., Engine]] = {"local": _local_engine, "ray": _ray_engine}


def make_engine(name: str, **kw) -> Engine:
    try:
        factory = ENGINES[name]
    except KeyError:
        raise ValueError(f"unknown engine {name!r}; valid: {', '.join(ENGINES)}") from None
    return factory(**kw)


__all__ = ["ENGINES", "Engine", "LocalEngine", "make_engine"]
