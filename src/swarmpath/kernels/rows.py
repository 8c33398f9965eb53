"""Elementwise passes over big grids, split by rows between a small pool of threads.

The kernels given to :func:`by_rows` release the GIL (``nogil=True``), so plain
Python threads run them in parallel; a forked child gets its own pool.
"""

from __future__ import annotations

import os
import threading
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager

import numpy as np

_POOL: ThreadPoolExecutor | None = None
_POOL_PID = -1
#: Elementwise passes over at least this many cells are split between threads.
PARALLEL_CELLS = 1 << 20


def _threads() -> int:
    return max(1, min(4, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1))


_LIMIT = threading.local()


@contextmanager
def one_thread_per_run():
    """In this block, this thread's kernels that run as a team of threads (the swarm
    step, the voxel search) run on one (runs that already share the cores, such as
    bench workers, must not also spin on each other's)."""
    old = getattr(_LIMIT, "one", False)
    _LIMIT.one = True
    try:
        yield
    finally:
        _LIMIT.one = old


def threads_override() -> int | None:
    """The thread count ``SWARMPATH_THREADS`` sets (at most 8), or None."""
    env = os.environ.get("SWARMPATH_THREADS", "").strip()
    return min(int(env), 8) if env.isdigit() and int(env) >= 1 else None


def team_threads() -> int:
    """Threads of a kernel that runs as a team: one per core, at most 2, and 1 inside
    :func:`one_thread_per_run`; ``SWARMPATH_THREADS`` overrides the count (1 turns the
    threads off). The results never depend on it."""
    forced = threads_override()
    if forced is not None:
        return forced
    if getattr(_LIMIT, "one", False):
        return 1
    return min(2, _threads())


def _pool() -> ThreadPoolExecutor:
    global _POOL, _POOL_PID
    if _POOL is None or _POOL_PID != os.getpid():  # a forked child gets its own pool
        _POOL = ThreadPoolExecutor(max_workers=_threads(), thread_name_prefix="swarmpath")
        _POOL_PID = os.getpid()
    return _POOL


def by_rows(kernel, h: int, cells: int, *args) -> None:
    """Run ``kernel(y0, y1, *args)`` over row ranges covering ``0..h``, in threads
    when ``cells`` is large (each row is written by exactly one call)."""
    t = _threads()
    if cells < PARALLEL_CELLS or t == 1 or h < 2 * t:
        kernel(0, h, *args)
        return
    cuts = np.linspace(0, h, t + 1).round().astype(int)
    futures = [_pool().submit(kernel, int(cuts[i]), int(cuts[i + 1]), *args) for i in range(t)]
    for f in futures:
        f.result()

