"""Where tasks run: local worker processes that end with their parent, or a Dask cluster.

:func:`run_tasks` maps a function over tasks in order on a :func:`process_pool`;
:func:`executor` gives a ``concurrent.futures.Executor`` for the sweep: this process, a
process pool, or the Dask cluster at a scheduler address
(``dask.distributed``: ``Client(address).get_executor()``). Every task builds its own
pybullet client from explicit seeds, so results are the same wherever it runs.
"""

from __future__ import annotations

import contextlib
import ctypes
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool

from icubwords_lib.base.checks import check_workers
from icubwords_lib.base.errors import InputError


def _end_with_parent(parent: int) -> None:
    """Pool initializer: make this worker end when its parent process ``parent`` ends.

    On Linux ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` has the kernel kill the worker when
    the parent dies, even by SIGKILL; a daemon thread that checks the parent's id every
    second is the fallback elsewhere (and covers the race of a parent dying before the
    prctl call). Ctrl-C is left to the parent, which stops the pool; SIGTERM ends the worker.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # the parent's handler (cli.main) is not for workers
    if hasattr(signal, "pthread_sigmask"):  # held by process_pool while it forked this worker
        signal.pthread_sigmask(signal.SIG_UNBLOCK, _HELD_SIGNALS)
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, name="end-with-parent", daemon=True).start()


#: prctl option: the signal a process gets when its parent dies (linux/prctl.h).
_PR_SET_PDEATHSIG = 1

#: The signals held (blocked) while the workers are forked, until each has set its own handlers.
_HELD_SIGNALS = frozenset({signal.SIGINT, signal.SIGTERM})


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """Block Ctrl-C and SIGTERM in this thread inside the block; one that arrives is delivered after.

    A forked worker starts with its parent's Python signal handlers (cli.main's SIGTERM handler,
    KeyboardInterrupt on Ctrl-C) until its initializer replaces them; a signal in that window would
    raise in the worker and print its traceback. Children inherit the blocked mask, and
    :func:`_end_with_parent` unblocks it once its own handlers are set.
    """
    if not hasattr(signal, "pthread_sigmask"):  # Windows: no fork, spawned workers start clean
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, _HELD_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def timed(call: tuple[Callable, object]) -> tuple[object, float]:
    """Worker side of a timed task: ``call`` is (function, task); returns (function(task), the
    seconds it took in the worker). Module level, so that it pickles."""
    fn, task = call
    t0 = time.perf_counter()
    result = fn(task)
    return result, time.perf_counter() - t0


def run_tasks(
    fn: Callable, tasks: Sequence, workers: int = 1, progress: Callable[[int], None] | None = None
) -> list:
    """Run ``fn`` over ``tasks`` in order, in ``workers`` processes; results in task order.

    Each task builds its own pybullet client inside the worker, so the results are
    the same whatever the number of workers. The workers end with this process (also
    when it is killed), and an error or Ctrl-C here stops them at once.
    """
    workers = check_workers(workers)
    results = []
    if workers == 1 or len(tasks) <= 1:
        for t in tasks:
            results.append(fn(t))
            if progress:
                progress(1)
        return results
    chunk = max(1, min(16, len(tasks) // (4 * workers)))
    with process_pool(workers) as pool:
        for r in pool.map(fn, tasks, chunksize=chunk):
            results.append(r)
            if progress:
                progress(1)
    return results


@contextlib.contextmanager
def process_pool(workers: int) -> Iterator[ProcessPoolExecutor]:
    """A pool of ``workers`` processes that end with this one (also when it is killed); an error or
    Ctrl-C inside the ``with`` stops them at once, and a worker that died gives one InputError line.

    fork where the system has it: works from scripts without a ``__main__`` guard and from
    notebooks; no pybullet client is open in the parent when a pool starts (every trial connects
    and disconnects its own).
    """
    methods = multiprocessing.get_all_start_methods()
    ctx = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
    pool = ProcessPoolExecutor(
        max_workers=workers, mp_context=ctx, initializer=_end_with_parent, initargs=(os.getpid(),)
    )
    try:
        with _signals_held():
            # a fork pool forks all its workers at the first task: hand it one with the signals held
            pool.submit(os.getpid)
        yield pool
    except BaseException as exc:  # an error, Ctrl-C: stop the workers now rather than after their tasks
        # no public API before 3.14 for the workers or the pool's manager thread
        processes = list((getattr(pool, "_processes", None) or {}).values())
        manager = getattr(pool, "_executor_manager_thread", None)
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in processes:
            proc.terminate()
        for proc in processes:
            proc.join()
        # The manager thread sees its workers gone, closes its wake-up pipe and ends. Wait for it:
        # left running, it races the interpreter's exit hook, which writes to that pipe while the
        # thread closes it (Python 3.11: "Exception ignored ... OSError: [Errno 9] Bad file
        # descriptor" on stderr after the one-line message for Ctrl-C).
        if manager is not None:
            manager.join(timeout=30)
        if isinstance(exc, BrokenProcessPool):
            raise InputError(
                "a worker process ended before its tasks were done (killed, or out of memory?); "
                "nothing was written for them; run again, perhaps with fewer --workers"
            ) from None
        raise
    pool.shutdown()


#: Seconds to wait for a Dask scheduler to have a worker before giving up with one line.
WAIT_FOR_DASK_WORKERS = 30.0


@contextlib.contextmanager
def executor(workers: int = 1, scheduler: str | None = None) -> Iterator[Executor | None]:
    """Where the tasks run: None (this process) for one worker, else a process pool, or the Dask
    cluster at ``scheduler`` (``dask.distributed``: ``Client(address).get_executor()``)."""
    if scheduler:
        try:
            from distributed import Client
        except ImportError:
            raise InputError(
                "--scheduler needs the dask.distributed package (pip install distributed)"
            ) from None
        from concurrent.futures import CancelledError

        from distributed.comm.core import CommClosedError

        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"cannot reach the Dask scheduler at {scheduler!r} ({exc})") from None
        try:
            try:
                client.wait_for_workers(1, timeout=WAIT_FOR_DASK_WORKERS)
            except TimeoutError:
                raise InputError(
                    f"the Dask scheduler at {scheduler!r} has no workers (waited "
                    f"{WAIT_FOR_DASK_WORKERS:g} s); start some with: dask worker {scheduler}"
                ) from None
            try:
                yield client.get_executor()
            except (CancelledError, CommClosedError) as exc:
                raise InputError(
                    f"the Dask scheduler at {scheduler!r} stopped answering ({type(exc).__name__}); finished "
                    "files are kept: run the same command again to carry on"
                ) from None
        finally:
            client.close()
        return
    workers = check_workers(workers)
    if workers == 1:
        yield None
        return
    with process_pool(workers) as pool:
        yield pool
