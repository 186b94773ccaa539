"""Threads of the batch calls.

The native batch entries (``armangle._core``: IK, the feasible sets, the limit-avoiding arm
angle, a capability map's values) split a batch over threads themselves (cpp/parallel.hpp),
with the GIL released: the public functions that call them take ``threads`` (None: the
default, :data:`THREADS`), checked by :func:`check_threads`. Each entry is computed on its own,
so a result is the same, bit for bit, for any thread count.

:func:`in_threads` is the older Python-side split (a pool of Python threads, each calling a
native range entry with the GIL released), kept for :func:`armangle.arm.nearest.ik_nearest`.
"""

from __future__ import annotations

import numbers
import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

from armangle import _core
from armangle.exceptions import InvalidArgumentError

__all__ = ["MAX_THREADS", "PARALLEL_MIN_ENTRIES", "THREADS", "check_threads", "in_threads"]

#: Threads of a batch call by default: ``ARMANGLE_THREADS`` if it is a positive integer, else
#: the CPUs this process may run on (its affinity mask); the native core reads it once, at import.
THREADS = int(_core.default_threads())
#: The most threads a call takes (more are cut to this many; a batch uses at most one per
#: few hundred entries anyway).
MAX_THREADS = 1 << 16
#: Entries per thread, at least, when :func:`in_threads` splits a batch.
PARALLEL_MIN_ENTRIES = 500


def check_threads(threads: object) -> int:
    """The thread count to pass to a native batch entry: 0 (its default, :data:`THREADS`) for
    None or 0, else the given count (at most :data:`MAX_THREADS`).

    Raises:
        InvalidArgumentError: Not None and not a whole number at least 0 (a bool, a float
            or a negative count).
    """
    if threads is None:
        return 0
    if isinstance(threads, bool) or not isinstance(threads, numbers.Integral) or int(threads) < 0:
        raise InvalidArgumentError("threads", threads,
                                   f"None or a whole number of threads (None or 0: the default, {THREADS})")
    return min(int(threads), MAX_THREADS)


def in_threads(n: int, run: Callable[[int, int], object], min_per_thread: int = PARALLEL_MIN_ENTRIES) -> None:
    """Run ``run(first, stop)`` over contiguous parts of n entries: in one call below
    ``2 * min_per_thread`` entries (or with one thread), else in up to THREADS threads
    (the native kernels release the GIL; each entry is computed on its own, so the
    result is the same, bit for bit, for any split)."""
    workers = min(THREADS, n // min_per_thread)
    if workers < 2:
        run(0, n)
        return
    cuts = [n * w // workers for w in range(workers + 1)]
    # The first part runs in this thread, the others in a pool kept between calls.
    done = [_pool().submit(run, a, b) for a, b in zip(cuts[1:-1], cuts[2:], strict=True)]
    try:
        run(cuts[0], cuts[1])
    finally:
        for d in done:
            d.result()  # waits for every part; re-raises a worker's exception


_POOL: list[ThreadPoolExecutor] = []


def _pool() -> ThreadPoolExecutor:
    """The process's worker threads for :func:`in_threads` (THREADS - 1 of them)."""
    if not _POOL:
        _POOL.append(ThreadPoolExecutor(max(THREADS - 1, 1), thread_name_prefix="armangle"))
    return _POOL[0]


# A forked child has none of its parent's threads: it starts a pool of its own.
os.register_at_fork(after_in_child=_POOL.clear)
