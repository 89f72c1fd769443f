"""The fuzzy engine's settings on the command line: the path from ``HANDYMAN_ENGINE`` and
the threads a batch is spread over (the core reads no environment and starts no thread)."""

from __future__ import annotations

import os
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager

from ..core.fuzzy.engine import BACKEND_ENV, PoolMap, resolve_backend

__all__ = ["batch_pool", "engine_backend"]


def engine_backend() -> str:
    """``backend=`` for the engines a command builds: ``HANDYMAN_ENGINE`` (``auto``,
    ``numpy`` or ``numba``; default ``auto``).

    Raises:
        HandymanError: an unknown value, or ``numba`` without numba installed (one line,
            naming the variable).
    """
    value = os.environ.get(BACKEND_ENV, "auto")
    resolve_backend(value, source=f"{BACKEND_ENV}=")
    return value.strip().lower() or "auto"


@contextmanager
def batch_pool() -> Iterator[PoolMap | None]:
    """A ``map`` over one thread per CPU this process may run on, for batch evaluation;
    None (serial) on a single CPU. The threads end when the block ends."""
    try:
        workers = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        workers = os.cpu_count() or 1
    if workers <= 1:
        yield None
        return
    with ThreadPoolExecutor(workers, thread_name_prefix="handyman-fis") as pool:
        yield pool.map
