"""Local worker processes: results in order, signals set before a worker can be hit, a clean stop."""

from __future__ import annotations

import os
import signal
import time

import pytest

from icubwords_lib.base.workers import process_pool, run_tasks


def _square(x: int) -> int:
    return x * x


def _signal_state(_: object = None) -> tuple[object, object, set[int]]:
    """In a worker: its SIGINT and SIGTERM handlers and the signals it blocks."""
    blocked = {int(s) for s in signal.pthread_sigmask(signal.SIG_BLOCK, [])}
    return signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM), blocked


def test_results_come_in_task_order_whatever_the_number_of_workers():
    tasks = list(range(23))
    expected = [t * t for t in tasks]
    assert run_tasks(_square, tasks, workers=2) == run_tasks(_square, tasks, workers=1) == expected


def test_workers_ignore_ctrl_c_die_by_sigterm_and_block_nothing():
    """The parent holds Ctrl-C and SIGTERM while it forks (so no worker runs the parent's handlers);
    each worker must have released them, or SIGTERM would never stop it."""
    before = signal.pthread_sigmask(signal.SIG_BLOCK, [])
    previous = signal.signal(signal.SIGTERM, lambda *_: None)  # a parent handler, as cli.main sets one
    try:
        with process_pool(2) as pool:
            states = list(pool.map(_signal_state, range(8)))
            assert signal.pthread_sigmask(signal.SIG_BLOCK, []) == before  # the parent's mask is back
    finally:
        signal.signal(signal.SIGTERM, previous)
    for on_int, on_term, blocked in states:
        assert on_int == signal.SIG_IGN and on_term == signal.SIG_DFL
        assert not blocked & {int(signal.SIGINT), int(signal.SIGTERM)}, blocked


def test_every_worker_is_forked_with_ctrl_c_and_sigterm_held(monkeypatch):
    """A forked worker runs its parent's Python handlers until its initializer replaces them; a
    signal in that window would raise there and print a traceback, so the fork happens with both held."""
    real_fork = os.fork
    held_at_fork = []

    def fork() -> int:
        held_at_fork.append({int(s) for s in signal.pthread_sigmask(signal.SIG_BLOCK, [])})
        return real_fork()

    monkeypatch.setattr(os, "fork", fork)
    with process_pool(2) as pool:
        assert len(held_at_fork) == 2  # both workers exist before the first task is handed over
        assert list(pool.map(_square, range(5))) == [0, 1, 4, 9, 16]
    assert len(held_at_fork) == 2
    for held in held_at_fork:
        assert {int(signal.SIGINT), int(signal.SIGTERM)} <= held, held


def test_ctrl_c_in_the_pool_stops_the_workers_and_the_pools_thread_before_it_goes_on():
    """Left running, the pool's manager thread races the interpreter's exit hook (Python 3.11 then
    prints "Exception ignored ... Bad file descriptor" after the one-line message)."""
    with pytest.raises(KeyboardInterrupt):
        with process_pool(2) as pool:
            assert pool.submit(os.getpid).result() != os.getpid()
            workers = list(pool._processes.values())
            manager = pool._executor_manager_thread
            raise KeyboardInterrupt
    assert not manager.is_alive()
    assert all(not w.is_alive() for w in workers)


def test_a_dask_scheduler_without_workers_is_one_line(monkeypatch):
    distributed = pytest.importorskip("distributed")
    from icubwords_lib.base import workers
    from icubwords_lib.base.errors import InputError

    monkeypatch.setattr(workers, "WAIT_FOR_DASK_WORKERS", 2.0)
    with distributed.LocalCluster(n_workers=0, processes=False, dashboard_address=None) as cluster:
        with pytest.raises(InputError, match="has no workers .waited 2 s.; start some with: dask worker"):
            with workers.executor(scheduler=cluster.scheduler_address):
                pass


def _sleep(seconds: float) -> float:
    time.sleep(seconds)
    return seconds


def test_a_dask_scheduler_that_stops_mid_run_is_one_line():
    distributed = pytest.importorskip("distributed")
    from icubwords_lib.base import workers
    from icubwords_lib.base.errors import InputError

    cluster = distributed.LocalCluster(
        n_workers=1, processes=False, threads_per_worker=1, dashboard_address=None
    )
    try:
        with pytest.raises(InputError, match="stopped answering .*run the same command again"):
            with workers.executor(scheduler=cluster.scheduler_address) as pool:
                future = pool.submit(_sleep, 6.0)
                time.sleep(1.0)
                cluster.close()
                future.result(timeout=60)
    finally:
        cluster.close()
