"""The live page's pure parts: the snapshot's JSON, the implied gesture, the history ring,
the slave's snapshot read from a real slave machine, and the page's elements; and the
browser view's rule that pictures are drawn only while a page asks for them."""

import json
import os
import re
import time
import urllib.request
from types import SimpleNamespace

import pytest
from hypothesis import given
from hypothesis import strategies as st

from handyman.core.histogram import DurationHistogram, DurationSummary
from handyman.core.link.codec import STATE_WORDS, StateWord, ValueWord, encode
from handyman.core.master.machine import TRANSITIONS, MasterState, MasterStatus
from handyman.core.slave import SlaveMachine
from handyman.core.vocabulary import Dof, TaskPosition
from handyman.edges.hands import load_hand, scene_path
from handyman.edges.live import (
    GLOVE_RATE,
    History,
    LinkHealth,
    LiveState,
    implied_gesture,
    page_html,
    state_json,
)
from handyman.edges.live.sides import MasterSide, SlaveSide

os.environ.setdefault("MUJOCO_GL", "egl")  # the page's process draws offscreen

PEER = ("127.0.0.1", 40000)


def _state(t=0.0, **kw) -> LiveState:
    base = dict(role="slave", t=t, uptime=t, glove_time=None, master=None, gesture=None,
                link=LinkHealth(0, 0, 0))  # fmt: skip
    base.update(kw)
    return LiveState(**base)


def test_the_implied_gesture_is_one_that_leads_into_the_state():
    # For every state word: the gesture it implies takes some state into it.
    for word in STATE_WORDS:
        status = word.status
        gesture = implied_gesture(status)
        assert any(g == gesture and new is status.state for (_, g), new in TRANSITIONS.items()), (
            status
        )
    assert implied_gesture(MasterStatus(MasterState.MANIPULATION3, Dof.XR)) == "XR"
    assert implied_gesture(MasterStatus(MasterState.FORMATION2)) == "formation2"


def test_the_slave_snapshot_as_json():
    s = _state(
        t=3.0,
        glove_time=2.0 / 90,
        master=MasterStatus(MasterState.MANIPULATION3, Dof.XR),
        gesture="XR",
        link=LinkHealth(2, 1, 0, None, 0.0123456, False, 1),
        task=TaskPosition.ZERO.with_value(Dof.XR, -12.0),
        hand_task=TaskPosition.ZERO.with_value(Dof.XR, -10.123),
        slave_state="manipulation",
        slave_mode="3",
        slave_manipulation=Dof.XR,
        hand_phase="hold",
        tick=DurationSummary(5000, 412e-6, 0.00083, 0.0024567),
    )
    zero = {d.value: 0.0 for d in Dof}
    assert state_json(s) == {
        "role": "slave",
        "uptime_s": 3.0,
        "glove_time": {
            "seconds": 0.02,
            "exact": False,
            "how": "datagrams heard ÷ 90 frames/s since the first one (behind by any "
            "datagram lost)",
        },
        "master": {
            "state": "manipulation3",
            "manipulation": "XR",
            "label": "manipulation · 3 fingers · XR",
            "short": "manipulation XR",
            "mode": "3",
            "mode_name": "3 fingers",
            "how": "the last state word heard on the link",
        },
        "gesture": {
            "name": "XR",
            "exact": False,
            "how": "implied by the master's state word: the gesture that leads to that state "
            "(the operator may be pausing on the grasp gesture)",
        },
        "slave": {
            "state": "manipulation",
            "mode": "3",
            "manipulation": "XR",
            "label": "manipulation · 3 fingers · XR",
            "short": "manipulation XR",
            "mode_name": "3 fingers",
            "holding": False,
            "hand": "hold",
        },
        "task": zero | {"XR": -12.0},
        "hand_task": zero | {"XR": -10.12},
        "units": {d.value: ("deg" if d.value.endswith("R") else "mm") for d in Dof},
        "link": {
            "datagrams": 2,
            "invalid": 1,
            "unknown_peer": 0,
            "rejected": None,
            "last_seen_s": 0.012,
            "lost": False,
            "losses": 1,
        },
        "armed": None,
        "tick": {"count": 5000, "p50_us": 412.0, "p99_us": 830.0, "max_us": 2456.7},
    }
    json.dumps(state_json(s))  # plain JSON: names and numbers only


def test_the_master_snapshot_says_its_gesture_and_time_are_exact():
    s = _state(role="master", glove_time=1.5, gesture="grasp3", armed=True,
               master=MasterStatus(MasterState.GRASP3), link=LinkHealth(135, 0))  # fmt: skip
    out = state_json(s)
    assert out["gesture"] == {
        "name": "grasp3", "exact": True, "how": "the last gesture the recogniser reported",
    }  # fmt: skip
    assert out["glove_time"]["exact"] is True and out["glove_time"]["seconds"] == 1.5
    assert out["slave"] is None and out["hand_task"] is None and out["tick"] is None
    assert out["master"]["label"] == "grasp · 3 fingers"


@given(st.lists(st.floats(0.0, 0.2), min_size=1, max_size=300), st.integers(1, 50))
def test_the_history_is_a_bounded_ring_numbered_from_zero(steps, maxlen):
    h = History(window=1.0, maxlen=maxlen)
    t = 0.0
    for k, dt in enumerate(steps):
        t += dt
        h.add(_state(t, task=TaskPosition.ZERO.with_value(Dof.ZT, float(k % 15))))
    assert len(h) == min(len(steps), maxlen) and h.next == len(steps)
    got = h.since(None, t)
    assert got["next"] == len(steps) and got["now"] == round(t, 3)
    assert all(t - x <= 1.0 + 1e-3 for x in got["t"])  # within the window
    assert got["t"] == sorted(got["t"])
    assert all(len(v) == len(got["t"]) for v in got["task"].values())
    assert got["hand_task"] is None or not got["t"]
    # The newest sample is always there; asking from next gives nothing new.
    assert got["task"]["ZT"][-1] == float((len(steps) - 1) % 15)
    assert h.since(h.next, t)["t"] == []
    assert len(h.since(h.next - 1, t)["t"]) == 1


def test_the_slave_side_reads_a_real_slave_machine():
    machine = SlaveMachine(start=10.0)
    side = SlaveSide()
    side.attach(machine, start=10.0, opener=None)
    before = side(10.5)
    assert (before.master, before.gesture, before.glove_time) == (None, None, None)
    assert before.link == LinkHealth(0, 0, 0, None, None, True, 0)
    t = 11.0
    words = [StateWord(MasterStatus(MasterState.GRASP3))] * 2 + [
        StateWord(MasterStatus(MasterState.MANIPULATION3, Dof.ZT))
    ] * 2 + [ValueWord(Dof.ZT, 3)] * 3  # fmt: skip
    for k, word in enumerate(words):
        machine.receive(bytes((encode(word),)), PEER, t + k / 90)
    machine.receive(b"\x00", PEER, t + 7 / 90)  # an invalid byte
    s = side(t + 8 / 90)
    assert s == LiveState(
        role="slave",
        t=t + 8 / 90,
        uptime=t + 8 / 90 - 10.0,
        glove_time=8 / GLOVE_RATE,
        master=MasterStatus(MasterState.MANIPULATION3, Dof.ZT),
        gesture="ZT",
        link=LinkHealth(8, 1, 0, None, s.link.last_seen, False, 0),
        task=TaskPosition.ZERO.with_value(Dof.ZT, 3.0),
        hand_task=None,
        slave_state="manipulation",
        slave_mode="3",
        slave_manipulation=Dof.ZT,
        holding=False,
        hand_phase=None,
    )
    assert abs(s.link.last_seen - 2 / 90) < 1e-9
    # The link is lost: the page keeps the last master state heard beside the flag.
    machine.tick(t + 1.0)
    lost = side(t + 1.0)
    assert lost.link.lost and lost.holding and lost.link.losses == 1
    assert lost.master == MasterStatus(MasterState.MANIPULATION3, Dof.ZT)


def test_the_slave_side_reads_the_hands_tick_times():
    # The hand's histogram as SimRobot.stats holds it; the side reads its summary, which
    # the page shows in the link panel.
    ticks = DurationHistogram()
    robot = SimpleNamespace(
        command=None, target=None, time=0.25, stats=SimpleNamespace(ticks=ticks)
    )
    side = SlaveSide(robot)  # type: ignore[arg-type]
    assert side(1.0).tick == DurationSummary(0, None, None, None)
    for k in range(250):
        ticks.add(400e-6 + k * 1e-6)
    assert side(1.5).tick.count == 0  # read once a second (they are since start)
    alone = side(2.0)
    assert alone.tick == ticks.summary() and alone.tick.count == 250
    side.attach(SlaveMachine(start=0.0), start=0.0, opener=None)
    ticks.add(3e-3)
    assert side(2.5).tick == alone.tick
    assert side(3.0).tick == ticks.summary() and side(3.0).tick.max == 3e-3
    assert state_json(side(3.0))["tick"]["count"] == 251


def test_the_master_side_keeps_the_last_recognised_gesture():
    session = type("S", (), {"status": MasterStatus(MasterState.GRASP3), "armed": True})()
    loop = type("L", (), {"session": session, "sent": 5, "send_errors": 1})()
    side = MasterSide(loop, start=1.0)  # type: ignore[arg-type]
    assert side(1.0).master is None
    frame = type("F", (), {"gesture": "grasp3", "task": TaskPosition.ZERO})()
    side.observe(0.5, frame)  # type: ignore[arg-type]
    side.observe(0.6, type("F", (), {"gesture": None, "task": TaskPosition.ZERO})())  # type: ignore[arg-type]
    s = side(3.0)
    assert (s.glove_time, s.gesture, s.master, s.uptime) == (0.6, "grasp3", session.status, 2.0)
    assert s.link == LinkHealth(5, 1)


def test_the_page_has_its_parts_and_no_outside_resources():
    page = page_html("slave", poll=20, frame=4)
    for element in ('id="master"', 'id="gesture"', 'id="slave"', 'id="glove"',
                    'id="frame"', '<canvas id="plot"', 'id="link"', 'id="task"'):  # fmt: skip
        assert element in page, element
    assert "state 20 times a second, the hand's picture 4 times a second" in page
    assert "const POLL = 50, FRAME = 250" in page
    assert "hand's 1 ms tick, p50 / p99" in page and "s.tick.p99_us" in page  # link panel
    assert not re.search(r"(src|href)=\"(https?:)?//", page)  # works offline
    assert "__" not in page.replace("__proto__", "")  # every placeholder filled
    master = page_html("master", poll=10, frame=None)
    assert 'id="frame"' not in master and "#hand{display:none}" in master


class _CountingSim:
    """What BrowserView needs of a SimRobot (the hand15 scene, at rest), counting the poses
    it reads to send for a picture."""

    snapshot_size = (64, 48)
    command = None
    target = None
    time = 0.0

    def __init__(self):
        mujoco = pytest.importorskip("mujoco")
        self.scene_file = scene_path(load_hand("hand15"))
        model = mujoco.MjModel.from_xml_path(str(self.scene_file))
        self._data = mujoco.MjData(model)
        self.poses = 0
        self.stats = SimpleNamespace(ticks=DurationHistogram())

    @property
    def data(self):
        self.poses += 1
        return self._data

    def add_observer(self, fn, period):
        self.observer = fn


def _until(what, seconds=30.0):
    deadline = time.monotonic() + seconds
    while not what():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.01)


def test_pictures_are_drawn_only_while_a_page_asks_for_them():
    from handyman.edges.mujoco.viewer import BrowserView

    sim = _CountingSim()
    view = BrowserView(sim, port=0)  # type: ignore[arg-type]
    try:
        assert sim.poses == 1  # the first picture, so a page has one at once
        sim.observer(sim)
        assert sim.poses == 1  # nobody watching: the loop only reads a clock
        _until(lambda: view.drawn)  # drawn by the page's own process
        png = urllib.request.urlopen(view.url + "frame.png", timeout=10).read()
        assert png.startswith(b"\x89PNG") and b"IHDR\x00\x00\x00\x40\x00\x00\x00\x30" in png
        _until(lambda: view.server.asked > float("-inf"))  # the child said a page asked
        sim.observer(sim)
        sim.observer(sim)
        assert sim.poses == 3
        state = json.loads(urllib.request.urlopen(view.url + "state.json", timeout=10).read())
        assert state["slave"]["state"] == "standby" and state["slave"]["holding"] is True
    finally:
        view.close()
