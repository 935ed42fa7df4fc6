"""Worker processes for batches of runs (bench, sweep).

Python LeafSystems hold the GIL, so runs parallelize over processes. On
Linux the pool forks: a worker starts in a fraction of a second with
pydrake already imported (measured 0.4 s for a pool of two, against 2.3 s
to spawn them, on a loaded 2-core machine), which matters for short runs.
Forking is safe while the parent runs no other thread (a lock held by
another thread would stay locked in the child), so the pool forks only
then, e.g. not after a Dask client started its event-loop thread; else,
and off Linux, it spawns.
"""

from __future__ import annotations

import multiprocessing
import sys
import threading
from concurrent.futures import ProcessPoolExecutor


def process_pool(workers: int) -> ProcessPoolExecutor:
    """A pool of ``workers`` processes (see the module doc for the start method)."""
    single_threaded = threading.active_count() == 1
    method = "fork" if sys.platform.startswith("linux") and single_threaded else "spawn"
    return ProcessPoolExecutor(max_workers=workers,
                               mp_context=multiprocessing.get_context(method))
