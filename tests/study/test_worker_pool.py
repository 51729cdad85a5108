"""The local engine's worker pool stops at once and leaves nothing running behind it."""

from __future__ import annotations

import signal
import time

import pytest

from ballcatch.study.engines.local import WorkerPool


class Stop(Exception):
    pass


def test_kill_mid_work_leaves_no_worker_and_no_pool_thread():
    """An error in the result callback (as Ctrl-C / SIGTERM through the CLI) kills the
    pool while two 60 s tasks run: afterwards the workers are dead and the executor's
    manager thread has finished (its pipes closed before the interpreter's exit hook,
    which otherwise races it and prints 'Bad file descriptor')."""
    pool = WorkerPool(2)
    seen = {}

    def on_result(i, value):
        ex = pool._pool
        seen.update(procs=list(ex._processes.values()), manager=ex._executor_manager_thread)
        raise Stop

    with pytest.raises(Stop):
        pool.map_unordered(time.sleep, [0.0, 60.0, 60.0], on_result)
    assert pool._pool is None
    assert len(seen["procs"]) == 2
    assert not any(p.is_alive() for p in seen["procs"])
    # killed mid-task (SIGTERM), not left to finish its 60 s sleep and exit on its own
    assert [p.exitcode for p in seen["procs"]] == [-signal.SIGTERM] * 2
    assert not seen["manager"].is_alive()
    pool.kill()  # a second kill (the CLI's finally blocks) is a no-op
    pool.close()
