"""The loops' scheduling: a real-time priority for the thread that steps the hand, and a
heap the garbage collector's full passes leave alone while a loop runs.

At the ordinary priority the 1 kHz loop shares its cores fairly with whatever else runs
there (a browser showing the live page, the master): the kernel may preempt a tick for a
time slice, and on a small machine that is what takes the tick's p99 over 1 ms
(``docs/hand.md``, "The live page"). ``SCHED_FIFO`` lets the loop's thread run whenever it
is ready. The loop sleeps between the master's datagrams, and Linux keeps 5 % of every
second for other work from real-time threads however busy they are
(``/proc/sys/kernel/sched_rt_runtime_us``), so it cannot lock the machine up. As
ros2_control's controller manager does for its loop, the slave asks for it by default
(``auto``) and runs on at the ordinary priority where the system refuses.
"""

from __future__ import annotations

import contextlib
import gc
import os
from collections.abc import Callable, Iterator

from ...errors import HandymanError

__all__ = [
    "PRIORITIES",
    "REALTIME_PRIORITY",
    "heap_frozen",
    "loop_priority",
    "real_time_refused",
    "run_in_real_time",
]

#: The choices of ``--priority``: ``auto`` asks for real time and runs on without it,
#: ``realtime`` requires it, ``normal`` does not ask.
PRIORITIES = ("auto", "realtime", "normal")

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


def _current() -> tuple[int, os.sched_param] | None:
    """The calling thread's policy and parameters, to put back; None where unknown."""
    if not (hasattr(os, "sched_getscheduler") and hasattr(os, "sched_getparam")):
        return None
    return os.sched_getscheduler(0), os.sched_getparam(0)


def _restore(before: tuple[int, os.sched_param] | None) -> None:
    if before is not None:
        with contextlib.suppress(OSError):
            os.sched_setscheduler(0, *before)


def real_time_refused() -> str | None:
    """Whether this process may run a thread in real time: None if so, else why not (the
    calling thread is asked and put back, so a refusal is known before anything starts)."""
    before = _current()
    refused = run_in_real_time()
    if refused is None:
        _restore(before)
    return refused


@contextlib.contextmanager
def loop_priority(choice: str, notice: Callable[[str], None]) -> Iterator[bool]:
    """Within the block the calling thread runs at ``choice`` (one of :data:`PRIORITIES`);
    yields whether it runs in real time, and puts the thread's scheduling back after.

    ``auto`` tells ``notice`` in one line when the system refuses and runs on at the
    ordinary priority.

    Raises:
        HandymanError: ``realtime`` and the system refuses it.
    """
    if choice not in PRIORITIES:
        raise ValueError(f"priority must be one of {', '.join(PRIORITIES)}, got {choice!r}")
    if choice == "normal":
        yield False
        return
    before = _current()
    refused = run_in_real_time()
    if refused is not None:
        if choice == "realtime":
            raise HandymanError(f"--priority realtime: {refused}")
        notice(f"real-time priority not available ({refused}); running at normal priority")
        yield False
        return
    try:
        yield True
    finally:
        _restore(before)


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
