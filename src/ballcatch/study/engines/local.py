"""The local engine: tasks in this process, or in a pool of worker processes."""

from __future__ import annotations

import multiprocessing as mp
import signal
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any

from ballcatch.study.execute import GroupTask, run_group


def _ignore_sigint() -> None:
    # Ctrl-C is handled by the parent, which stops the pool.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class WorkerPool:
    """Spawned worker processes, started on first use and kept until :meth:`close`.

    Spawned (not forked): the parent may hold library threads (Arrow's). A worker
    that dies raises BrokenProcessPool instead of hanging; Ctrl-C or an error in
    :meth:`map_unordered` stops the workers at once.
    """

    def __init__(self, workers: int):
        self.workers = workers
        self._pool: ProcessPoolExecutor | None = None

    def map_unordered(self, func: Callable[[Any], Any], items: Iterable,
                      on_result: Callable[[int, Any], None]) -> None:
        """Call ``func`` on every item; ``on_result(i, value)`` here as each finishes."""
        items = list(items)
        if not items:
            return
        if self._pool is None:
            self._pool = ProcessPoolExecutor(max_workers=self.workers,
                                             mp_context=mp.get_context("spawn"),
                                             initializer=_ignore_sigint)
        try:
            futures = {self._pool.submit(func, it): i for i, it in enumerate(items)}
            pending = set(futures)
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for f in sorted(done, key=futures.__getitem__):
                    on_result(futures[f], f.result())
        except BaseException:
            self.kill()
            raise

    def kill(self) -> None:
        """Stop at once: cancel queued work and terminate the running workers."""
        pool, self._pool = self._pool, None
        if pool is None:
            return
        procs = list((getattr(pool, "_processes", None) or {}).values())  # no public API
        pool.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            if p.is_alive():
                p.terminate()
        for p in procs:
            p.join(timeout=5)

    def close(self) -> None:
        pool, self._pool = self._pool, None
        if pool is not None:
            pool.shutdown(wait=True)


class LocalEngine:
    """Run tasks with ``workers`` processes (1: in this process), largest tasks first;
    each finished task is handed back at once. The worker pool stays up until
    :meth:`close`, so the report's figures can be rendered in it too (:meth:`map`)."""

    name = "local"

    def __init__(self, workers: int = 2):
        if workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        self.workers = workers
        self._pool = WorkerPool(workers) if workers > 1 else None

    def run(self, tasks: list[GroupTask], on_done) -> None:
        if not tasks:
            return
        if self._pool is None or len(tasks) == 1:
            for task in tasks:
                on_done(task, run_group(task))
            return
        self._pool.map_unordered(run_group, tasks, lambda i, res: on_done(tasks[i], res))

    def map(self, func: Callable[[Any], Any], items: list) -> list:
        """``[func(x) for x in items]``, in the worker pool when there is one."""
        if self._pool is None or len(items) < 12:  # a few figures: not worth the workers
            return [func(x) for x in items]
        out: list = [None] * len(items)
        self._pool.map_unordered(func, items, out.__setitem__)
        return out

    def close(self) -> None:
        if self._pool is not None:
            self._pool.close()
