"""Large elementwise work split over two threads (numpy releases the GIL in large array operations).

Two helpers, used by the mesh preparation, the mesh caches and the part frame on
large meshes:

* :func:`for_chunks` runs ``fn(start, stop)`` over the chunks of a range of rows,
  the first half of the chunks on the calling thread and the second half on one
  worker thread, and returns the results in chunk order;
* :class:`Background` runs one job on a second thread while the calling thread
  does something else.

The results are the same bit for bit as on one thread: only work whose value
for a row does not depend on which other rows are computed with it is split
(each chunk writes its own rows of a preallocated output, or returns a value the
caller combines in chunk order), so the split changes when a row is computed,
never how.

Both are off (everything on the calling thread) for fewer than
:data:`MIN_ROWS` rows, on a machine with one usable core, inside a worker or
background thread (no nested splits: a worker never waits for another), and with
``NUSLICE_WORKERS=1`` in the environment. A split while a :class:`Background`
job runs shares the two cores with it (the operating system interleaves them; no
work is lost, and the split's second half goes on alone once the job is done).
"""

from __future__ import annotations

import contextlib
import os
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import TypeVar

import numpy as np

__all__ = ["MIN_ROWS", "Background", "executor", "for_chunks", "workers"]

T = TypeVar("T")

#: Rows below which a job stays on the calling thread (the hand-over costs more than it saves).
MIN_ROWS = 200_000

_lock = threading.Lock()
_local = threading.local()
_pool: ThreadPoolExecutor | None = None


def _after_fork_in_child() -> None:
    """A forked child (``sweep``'s worker processes) has no worker thread: it starts its own pool when it needs one."""
    global _pool, _lock, _local
    _pool, _lock, _local = None, threading.Lock(), threading.local()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_after_fork_in_child)


def workers() -> int:
    """Threads a job may use: 2 on a machine with two or more usable cores, else 1.

    ``NUSLICE_WORKERS=1`` in the environment keeps everything on the calling thread.
    """
    if os.environ.get("NUSLICE_WORKERS", "").strip() == "1":
        return 1
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cores = os.cpu_count() or 1
    return 2 if cores >= 2 else 1


def _mark_worker() -> None:
    _local.worker = True


def executor() -> ThreadPoolExecutor:
    """The one worker thread's pool (made on first use; a forked child makes its own)."""
    global _pool
    if _pool is None:
        with _lock:
            if _pool is None:
                _pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="nuslice-worker", initializer=_mark_worker)
    return _pool


def _split(rows: int) -> bool:
    """Whether a job of ``rows`` rows is split over two threads now."""
    return rows >= MIN_ROWS and not getattr(_local, "worker", False) and workers() > 1


def for_chunks(fn: Callable[[int, int], T], n: int, chunk: int) -> list[T]:
    """``[fn(s, min(n, s + chunk)) for s in range(0, n, chunk)]``, over two threads for a large ``n``.

    Parameters
    ----------
    fn : callable
        ``fn(start, stop)`` for one chunk of rows. It must only write rows
        ``start:stop`` of shared outputs (chunks run concurrently).
    n : int
        Number of rows.
    chunk : int
        Rows per chunk (positive).

    Returns
    -------
    list
        The chunks' results, in chunk order (empty for ``n == 0``).

    Notes
    -----
    When a chunk raises, the other thread's chunks are waited for and the first
    error (in chunk order) is raised. The worker's chunks run under the calling
    thread's numpy error state (``np.errstate`` is per thread).
    """
    starts: Sequence[int] = range(0, n, chunk)
    if len(starts) < 2 or not _split(n):
        return [fn(s, min(n, s + chunk)) for s in starts]
    half = (len(starts) + 1) // 2
    err = np.geterr()  # numpy's error state is the calling thread's: the worker takes it over

    def second() -> list[T]:
        with np.errstate(**err):
            return [fn(s, min(n, s + chunk)) for s in starts[half:]]

    future = executor().submit(second)
    try:
        first = [fn(s, min(n, s + chunk)) for s in starts[:half]]
    except BaseException:
        with contextlib.suppress(BaseException):  # the calling thread's error (an earlier chunk) is the one raised
            future.result()
        raise
    return first + future.result()


class Background:
    """``fn()`` on a second thread for a job of ``rows`` rows or more (:data:`MIN_ROWS`), else at once.

    :meth:`result` waits for it and re-raises what it raised. Inside the job,
    :func:`for_chunks` keeps its work on the job's thread.
    """

    def __init__(self, fn: Callable[[], object], rows: int, *, name: str = "nuslice-background") -> None:
        self._fn, self._value, self._error, self._thread = fn, None, None, None
        self._err = np.geterr()  # (the job runs under the calling thread's numpy error state)
        if _split(rows):
            self._thread = threading.Thread(target=self._run_marked, name=name, daemon=True)
            self._thread.start()
        else:
            self._run()

    def _run(self) -> None:
        try:
            self._value = self._fn()
        except BaseException as exc:  # handed to the waiting thread
            self._error = exc

    def _run_marked(self) -> None:
        _local.worker = True
        with np.errstate(**self._err):
            self._run()

    def result(self):
        """The job's value (waits for it); re-raises its error."""
        if self._thread is not None:
            self._thread.join()
        if self._error is not None:
            raise self._error
        return self._value
