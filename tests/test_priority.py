"""The slave loop's real-time priority (``handyman slave --priority realtime``)."""

from __future__ import annotations

import os

import pytest

from handyman.cli import main
from handyman.edges.loops import priority
from handyman.edges.loops.priority import REALTIME_PRIORITY, run_in_real_time

pytestmark = pytest.mark.skipif(not hasattr(os, "SCHED_FIFO"), reason="no SCHED_FIFO here")


def test_it_asks_for_fifo_for_the_calling_thread(monkeypatch):
    asked = []
    monkeypatch.setattr(os, "sched_setscheduler", lambda *a: asked.append(a))
    assert run_in_real_time() is None
    ((pid, policy, param),) = asked
    assert (pid, policy, param.sched_priority) == (0, os.SCHED_FIFO, REALTIME_PRIORITY)


def test_a_refusal_says_why_and_what_would_allow_it(monkeypatch):
    def refuse(*_):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    why = run_in_real_time()
    assert why is not None and "refused it (Operation not permitted)" in why
    assert "CAP_SYS_NICE" in why


def test_without_real_time_scheduling_it_says_so(monkeypatch):
    monkeypatch.delattr(os, "sched_setscheduler")
    assert run_in_real_time() == "this system has no real-time scheduling"


def test_by_default_the_slave_asks_and_runs_on_at_normal_priority_when_refused(monkeypatch, capsys):
    monkeypatch.setattr(priority, "run_in_real_time", lambda: "the system refused it (no)")
    code = main(["slave", "--listen", "udp://127.0.0.1:0", "--idle-exit", "0.2"])
    err = capsys.readouterr().err
    assert code == 0
    assert (
        "handyman: slave: real-time priority not available (the system refused it (no)); "
        "running at normal priority\n"
    ) in err
    assert "idle, exiting" in err


def test_realtime_refused_is_a_one_line_error_before_anything_starts(monkeypatch, capsys):
    monkeypatch.setattr(priority, "run_in_real_time", lambda: "the system refused it (no)")
    code = main(["slave", "--listen", "udp://127.0.0.1:0", "--priority", "realtime"])
    err = capsys.readouterr().err
    assert code == 1
    assert err == "handyman: error: --priority realtime: the system refused it (no)\n"


def test_normal_does_not_ask(monkeypatch, capsys):
    asked = []
    monkeypatch.setattr(priority, "run_in_real_time", lambda: asked.append(1))
    args = ["slave", "--listen", "udp://127.0.0.1:0", "--idle-exit", "0.2"]
    assert main([*args, "--priority", "normal"]) == 0
    assert asked == []
    assert main(args) == 0  # auto
    assert main([*args, "--priority", "realtime"]) == 0  # probed, then asked for the loop
    assert asked == [1, 1, 1]
    assert "priority" not in capsys.readouterr().err


def test_the_loop_thread_gets_its_scheduling_back_after(monkeypatch):
    """In-process (an API caller, the tests) the thread that ran the loop is ordinary work
    again once the loop is over, granted or not."""
    calls = []
    monkeypatch.setattr(os, "sched_setscheduler", lambda *a: calls.append((a[0], a[1])))
    monkeypatch.setattr(os, "sched_getscheduler", lambda pid: os.SCHED_OTHER)
    with priority.loop_priority("auto", notice=print) as real_time:
        assert real_time and calls == [(0, os.SCHED_FIFO)]
    assert calls == [(0, os.SCHED_FIFO), (0, os.SCHED_OTHER)]
    assert priority.real_time_refused() is None
    assert calls[2:] == [(0, os.SCHED_FIFO), (0, os.SCHED_OTHER)]  # the probe puts it back
    with priority.loop_priority("normal", notice=print) as real_time:
        assert not real_time
    assert len(calls) == 4


def test_the_heap_is_frozen_only_within_the_block():
    import gc

    assert gc.get_freeze_count() == 0
    with priority.heap_frozen():
        assert gc.get_freeze_count() > 1000  # what was loaded: modules, this test session
    assert gc.get_freeze_count() == 0
    with pytest.raises(RuntimeError), priority.heap_frozen():
        raise RuntimeError("the loop failed")
    assert gc.get_freeze_count() == 0


@pytest.mark.skipif(not os.path.isdir("/proc/self/task"), reason="no per-thread /proc")
def test_a_closing_render_worker_puts_its_idle_threads_back_to_normal():
    """An idle-scheduled render thread on a busy machine may never run: once the robot has
    stopped, its queued pictures are finished at ordinary priority."""
    import threading

    from handyman.edges.mujoco import render

    ready, release = threading.Event(), threading.Event()
    seen = {}

    def idle_worker():
        render.yield_to_the_robot()
        seen["before"] = os.sched_getscheduler(0)
        ready.set()
        release.wait(10)
        seen["after"] = os.sched_getscheduler(0)

    older = render._threads()
    worker = threading.Thread(target=idle_worker)
    worker.start()
    assert ready.wait(10)
    render._back_to_normal(render._threads() - older)
    release.set()
    worker.join(10)
    assert seen == {"before": os.SCHED_IDLE, "after": os.SCHED_OTHER}
    assert os.sched_getscheduler(0) == os.SCHED_OTHER  # the caller's own thread untouched
