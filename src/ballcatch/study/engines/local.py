"""The local engine: tasks in this process, or in a pool of worker processes."""

from __future__ import annotations

import ctypes
import multiprocessing as mp
import os
import signal
import sys
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any

from ballcatch.study.execute import GroupTask, run_group

PR_SET_PDEATHSIG = 1  # <linux/prctl.h>


def die_with_parent(parent_pid: int, sig: int = signal.SIGTERM) -> bool:
    """Ask Linux to send ``sig`` to this process when its parent dies (``PR_SET_PDEATHSIG``),
    and exit at once if the parent ``parent_pid`` is already gone. False where unsupported."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        ok = libc.prctl(PR_SET_PDEATHSIG, int(sig), 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False
    if os.getppid() != parent_pid:  # the parent died before the prctl: nobody will signal us
        os._exit(1)
    return ok


def _worker_init(parent_pid: int) -> None:
    # Ctrl-C is handled by the parent, which stops the pool; a parent killed outright
    # (SIGKILL) takes the workers with it (SIGTERM), and then the resource tracker,
    # which exits once nobody holds its pipe.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent(parent_pid)


class WorkerPool:
    """Spawned worker processes, started on first use and kept until :meth:`close`.

    Spawned (not forked): the parent may hold library threads (Arrow's). A worker
    that dies raises BrokenProcessPool instead of hanging; Ctrl-C (or SIGTERM/SIGHUP
    through the CLI) or an error in :meth:`map_unordered` stops the workers at once;
    a parent killed outright takes them with it (:func:`die_with_parent`: the pool
    must be used from the thread that created it, as the parent-death signal follows
    the creating thread).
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
                                             initializer=_worker_init,
                                             initargs=(os.getpid(),))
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
        """Stop at once: cancel queued work and terminate the running workers; returns once
        the pool's own manager thread has reaped them and closed its pipes (or after 5 s)."""
        pool, self._pool = self._pool, None
        if pool is None:
            return
        procs = list((getattr(pool, "_processes", None) or {}).values())  # no public API
        manager = getattr(pool, "_executor_manager_thread", None)
        pool.shutdown(wait=False, cancel_futures=True)
        # SIGTERM only: no is_alive()/join() from this thread. The manager thread reaps its
        # workers itself, and two threads in waitpid() on one child can leave one blocked
        # for good — the manager, which the interpreter's exit hook then joins forever.
        for p in procs:
            p.terminate()
        if manager is not None:
            # Left running, the manager also races that exit hook, which writes to the
            # pipe it closes (CPython 3.11: "OSError: Bad file descriptor" at exit).
            manager.join(timeout=5)
        else:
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
