"""Batches spread over worker threads that the caller owns.

The core starts no thread: an :class:`~handyman.core.fuzzy.engine.Engine` evaluates on the
calling thread unless it is given a :data:`PoolMap`, a ``map``-style callable that runs a
function on every item, in any thread, and returns an iterable of the results (consuming it
waits for them and re-raises the first error). ``concurrent.futures.ThreadPoolExecutor.map``
is one; the command line passes one (``handyman.cli._engine``). Frames are independent, so
how a batch is cut changes no number.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence

__all__ = ["SERIAL_MAX", "PoolMap", "run_chunks"]

#: ``pool_map(fn, starts)``: calls ``fn(start)`` for every start, in any thread.
PoolMap = Callable[[Callable[[int], None], Sequence[int]], Iterable[object]]

SERIAL_MAX = 512  # batches up to this many frames run on the calling thread
# Chunks per batch: several per worker, so that a core busy with another process does not
# hold back the batch, and few enough that handing them out costs nothing measurable.
_CHUNKS = 32


def run_chunks(block: Callable[[int, int], None], n: int, pool_map: PoolMap | None) -> None:
    """Call ``block(lo, hi)`` over frames ``0 .. n`` in disjoint chunks: in one call on the
    calling thread without a pool or for small batches (threads would cost more than they
    save), else in chunks of at least :data:`SERIAL_MAX` frames through ``pool_map``."""
    if pool_map is None or n <= SERIAL_MAX:
        block(0, n)
        return
    size = max(SERIAL_MAX, -(-n // _CHUNKS))

    def work(lo: int) -> None:
        block(lo, min(n, lo + size))

    for _ in pool_map(work, range(0, n, size)):
        pass
