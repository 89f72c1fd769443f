"""The master and slave loops: glove → link → slave, with JSON-lines logs and clean stops.

These are the edges around the pure cores (:class:`~handyman.core.master.session.MasterSession`,
:class:`~handyman.core.slave.SlaveMachine`): they read frames, call the recognizer, send and
receive datagrams through a :class:`~handyman.core.link.transport.Sender` /
:class:`~handyman.core.link.transport.Receiver`, keep time with an injected clock and write
the logs. The CLI verbs ``handyman master`` and ``handyman slave`` are thin wrappers.

Logs are JSON lines (``docs/protocol.md``, "Logs"). Both sides write ``state`` events on
every change of task state, ``stats`` once a second and a ``final`` line on exit, with task
values in deg and mm. The master's ``t`` is the glove frame's time, the slave's is seconds
since it started.

The loops live in :mod:`.master` (:func:`run_master`, :class:`MasterLoop`), :mod:`.slave`
(:func:`run_slave`), :mod:`.logs` (:class:`JsonLog`) and :mod:`.signals`
(:func:`handle_signals`); this module gathers their public names.
"""

from __future__ import annotations

from ...core.master.pipeline import Recognize, recognize_with
from .logs import JsonLog
from .master import (
    MISMATCH_HINT,
    MasterLoop,
    MasterSummary,
    guard_event,
    run_master,
)
from .signals import handle_signals
from .slave import Robot, SlaveSummary, run_slave

__all__ = [
    "MISMATCH_HINT",
    "JsonLog",
    "MasterLoop",
    "MasterSummary",
    "Recognize",
    "Robot",
    "SlaveSummary",
    "guard_event",
    "handle_signals",
    "recognize_with",
    "run_master",
    "run_slave",
]
