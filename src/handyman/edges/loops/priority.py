"""The loops' scheduling: a real-time priority for the thread that steps the hand, and a
heap the garbage collector's full passes leave alone while a loop runs.

At the default priority the 1 kHz loop shares its cores fairly with whatever else runs
there (a browser showing the live page, the master): the kernel may preempt a tick for a
time slice, and on a small machine that is what takes the tick's p99 over 1 ms
(``docs/hand.md``, "The live page"). ``SCHED_FIFO`` lets the loop's thread run whenever it
is ready. The loop sleeps between the master's datagrams, and Linux keeps 5 % of every
second for other work from real-time threads however busy they are
(``/proc/sys/kernel/sched_rt_runtime_us``), so it cannot lock the machine up.
"""

from __future__ import annotations

import contextlib
import gc
import os
from collections.abc import Iterator

__all__ = ["REALTIME_PRIORITY", "heap_frozen", "run_in_real_time"]

#: The ``SCHED_FIFO`` priority asked for (1-99): above ordinary work, below the kernel's
#: own real-time threads (50 and up).
REALTIME_PRIORITY = 10


def run_in_real_time(priority: int = REALTIME_PRIORITY) -> str | None:
    """Put the calling thread (and the threads it starts later) at ``SCHED_FIFO``
    ``priority``; None when done, else why not, in words.

    Threads and processes started before keep their priority, so a live page's process
    and a status thread stay ordinary work; a render thread started later puts itself
    back at ``SCHED_IDLE`` (:func:`handyman.edges.mujoco.render.yield_to_the_robot`).
    """
    setter = getattr(os, "sched_setscheduler", None)
    if setter is None or not hasattr(os, "SCHED_FIFO"):
        return "this system has no real-time scheduling"
    try:
        setter(0, os.SCHED_FIFO, os.sched_param(priority))
    except OSError as exc:
        return (
            f"the system refused it ({exc.strerror}); it needs root, CAP_SYS_NICE or an "
            "rtprio limit (limits.conf)"
        )
    return None


@contextlib.contextmanager
def heap_frozen() -> Iterator[None]:
    """Within the block, what was loaded before it (modules, MuJoCo, the recogniser's
    engines) stays out of the garbage collector's full passes.

    It lives as long as the loop does, and a full pass walks all of it: with the fuzzy
    recogniser built that is about a hundred thousand objects, a pass that held a master
    frame for tens of milliseconds (``docs/performance.md``, "Garbage collection").
    """
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()
