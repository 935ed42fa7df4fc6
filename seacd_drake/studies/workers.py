"""Worker processes for batches of runs (bench, sweep).

Python LeafSystems hold the GIL, so runs parallelize over processes. On
Linux the pool forks: a worker starts in a fraction of a second with
pydrake already imported (measured 0.4 s for a pool of two, against 2.3 s
to spawn them, on a loaded 2-core machine), which matters for short runs.
Forking is safe while the parent runs no other thread (a lock held by
another thread would stay locked in the child), so the pool forks only
then, e.g. not after a Dask client started its event-loop thread; else,
and off Linux, it spawns.

Workers die with their parent however it dies (SIGKILL included): on Linux
the kernel sends them SIGKILL when it goes (``PR_SET_PDEATHSIG``), and
everywhere a watchdog thread in each worker ends it once its parent pid
changes (the portable fallback, within :data:`WATCHDOG_PERIOD_S`).
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from typing import Any


def process_pool(workers: int) -> ProcessPoolExecutor:
    """A pool of ``workers`` processes (see the module doc for the start method)."""
    single_threaded = threading.active_count() == 1
    method = "fork" if sys.platform.startswith("linux") and single_threaded else "spawn"
    return ProcessPoolExecutor(
        max_workers=workers,
        mp_context=multiprocessing.get_context(method),
        initializer=_worker_init,
        initargs=(os.getpid(),),
    )


#: how often a worker's watchdog looks at its parent pid
WATCHDOG_PERIOD_S = 0.5
#: ``prctl`` option: the signal a process gets when its parent dies
PR_SET_PDEATHSIG = 1


def _worker_init(parent: int) -> None:
    _worker_signals()
    die_with_parent(parent)


def die_with_parent(parent: int, period_s: float = WATCHDOG_PERIOD_S) -> bool:
    """End this process when ``parent`` (its parent's pid) dies, however it
    dies; returns whether the kernel does it (Linux ``PR_SET_PDEATHSIG``),
    besides the watchdog thread that does it everywhere.

    The kernel's signal comes when the parent *thread* that started this
    process ends, so start pools from a thread that outlives them (the
    main thread, as bench and sweep do). A parent that died before this
    call is caught by the pid check right after it.
    """
    by_kernel = False
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            by_kernel = libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0
        except (OSError, AttributeError):
            by_kernel = False
    if os.getppid() != parent:
        os.kill(os.getpid(), signal.SIGKILL)
    watch_parent(parent, period_s)
    return by_kernel


def watch_parent(parent: int, period_s: float = WATCHDOG_PERIOD_S) -> threading.Thread:
    """A daemon thread that SIGKILLs this process once its parent pid is no
    longer ``parent`` (the parent died and the process was re-parented)."""

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(period_s)
        os.kill(os.getpid(), signal.SIGKILL)

    thread = threading.Thread(target=watch, name="seacd-parent-watchdog", daemon=True)
    thread.start()
    return thread


def _worker_signals() -> None:
    """Workers die at once on SIGTERM (a forked worker inherits the parent's
    handler, and an exception raised inside a Drake callback is not a
    reliable way out of a run); Ctrl-C is the parent's to handle."""
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def stop_workers(pool: ProcessPoolExecutor) -> None:
    """Cancel what has not started and end the workers now: an interrupted
    batch must not leave processes finishing runs nobody will read."""
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        if process.is_alive():
            process.kill()
    pool.shutdown(wait=False, cancel_futures=True)


#: runs a pool takes per process before it is replaced by a fresh one
#: (see :func:`resilient_map`)
TASKS_PER_WORKER = 50


def resilient_map(
    func: Callable[[Any], Any],
    items: Sequence[Any],
    workers: int,
    on_crash: Callable[[Any], Any],
    order: Sequence[int] | None = None,
    tasks_per_worker: int | None = TASKS_PER_WORKER,
) -> Iterator[tuple[int, Any]]:
    """``(index, func(item))`` pairs as they finish, on ``workers`` processes,
    submitted in ``order``, surviving workers that die.

    A run that kills its process (a C++ abort, a segfault, ``os._exit``)
    breaks the whole pool, and every run in flight fails with it. Those
    runs are retried one at a time, each in a fresh one-process pool; one
    that kills that too gives ``on_crash(item)`` as its result. Then the
    rest continue on a fresh pool.

    Worker memory stays flat in the number of runs: a pool is given at most
    ``workers * tasks_per_worker`` runs, then replaced by a fresh one (None:
    never). Each run leaves a little behind that no collector can free:
    pydrake keeps a Python LeafSystem that declares events alive for the
    process's life, and its diagram with it (a sweep of the ideal
    robustness spec: under 1 MB a run once the run's samples are dropped;
    ``benchmarks/sweep_memory.py`` measures it). A new pool forks again (the
    old one is shut down first, so the parent has no other thread), about
    0.4 s.
    """
    if tasks_per_worker is not None and tasks_per_worker < 1:
        raise ValueError(f"tasks_per_worker = {tasks_per_worker} is out of range: accepted >= 1")
    pending = list(order) if order is not None else list(range(len(items)))
    while pending:
        suspects: list[int] = []
        batch = pending if tasks_per_worker is None else pending[: workers * tasks_per_worker]
        with process_pool(min(workers, len(batch))) as pool:
            futures = {pool.submit(func, items[i]): i for i in batch}
            try:
                for future in as_completed(futures):
                    i = futures[future]
                    try:
                        result = future.result()
                    except BrokenProcessPool:
                        suspects.append(i)
                        continue
                    pending.remove(i)
                    yield i, result
            except BaseException:  # Ctrl-C, SIGTERM, an error in the caller
                stop_workers(pool)
                raise
        for i in suspects:  # alone, so a crash names its run
            with process_pool(1) as pool:
                try:
                    result = pool.submit(func, items[i]).result()
                except BrokenProcessPool:
                    result = on_crash(items[i])
            pending.remove(i)
            yield i, result


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def terminate_as_interrupt() -> None:
    """Make SIGTERM (``kill``, a batch system's stop) end a batch the way
    Ctrl-C does: runs in flight are abandoned, rows already written kept."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _interrupt)


def max_workers() -> int:
    """The most worker processes ``--workers`` takes: 4 per core (runs are
    CPU-bound, so more only add memory: a forked worker grows to hundreds of
    MB in its runs, and 10**5 of them were accepted)."""
    return 4 * (os.cpu_count() or 1)
