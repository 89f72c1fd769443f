"""Glove faults end to end: emulator on a pty → serial driver → guarded master → slave.

Each test injects one fault while the operator is manipulating (XT in five-finger mode)
and keeps trying to move through and after it. The master must fall silent (the slave's
watchdog then holds the robot), say why, recover when the glove does, and move nothing
until the operator shows standby. The slave is replayed on the datagrams' send times.

The operator is scripted in the frames: sensor PalmArch carries a gesture code a test
recognizer reads (the recognizer is not under test here), sensors 0 and 1 the frame's
index, and eight sensors jitter like real ones.
"""

import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from _helpers import read_jsonl, wait_until

pytest.importorskip("serial", reason="the serial driver needs pyserial (extra 'serial')")

from handyman.core.frame import GloveFrame
from handyman.core.master.session import MasterSession
from handyman.core.sensors import RAW_MAX, RAW_MIN
from handyman.core.slave import SlaveConfig, SlaveMachine, SlaveState
from handyman.core.vocabulary import Dof, TaskPosition
from handyman.edges.glove import open_glove
from handyman.edges.glove.emulator import Faults, GloveEmulator
from handyman.edges.glove.health import (
    GloveFault,
    GloveMonitor,
    GloveRecovered,
    GuardedGlove,
    HealthConfig,
)
from handyman.edges.glove.source import GloveSource
from handyman.edges.loops.runner import JsonLog, MasterLoop, MasterSummary, run_master
from handyman.errors import GloveDisconnected

RATE = 750.0  # Hz the emulator streams at: a test takes under a second
TIMEOUT = 0.3  # s, the driver's read timeout
STARTUP = 120.0  # s, a liveness limit for a master process to open the glove
WATCHDOG = 0.1  # s, the slave's default
CODE, XT_SENSOR = 19, 4  # PalmArch: gesture code; IndexMCP: XT's measured joint
NOISE = slice(11, 19)
CODES = {10: "standby", 20: "grasp5", 30: "XT"}
SENSOR_INDEX = {dof: XT_SENSOR if dof is Dof.XT else 5 + i for i, dof in enumerate(Dof)}

F0, F1 = 100, 250  # the fault covers frames [F0, F1)
# (first frame, gesture) of the operator's script: grasp, move XT, keep moving XT through
# and after the fault, standby, grasp and move XT again.
SCRIPT = [(0, "standby"), (20, "grasp5"), (40, "XT"), (400, "standby"), (440, "grasp5"),
          (460, "XT")]  # fmt: skip
N_FRAMES = 520


def script_frames(n=N_FRAMES, seed=0):
    rng = np.random.default_rng(seed)
    code = {v: k for k, v in CODES.items()}
    out = []
    for i in range(n):
        values = np.full(22, 120)
        values[0], values[1] = 2 + i % 250, 2 + i // 250  # off the rails
        values[NOISE] = rng.integers(100, 150, 8)
        values[XT_SENSOR] = 100 + i // 4  # the finger keeps moving: 0.125 mm/frame on XT
        values[CODE] = code[max(g for g in SCRIPT if g[0] <= i)[1]]
        out.append(GloveFrame(i / 90, values))
    return out


def recognize(frame, status):
    return CODES.get(int(frame.values[CODE]))


def index_of(values):
    return int(values[0]) - 2 + 250 * (int(values[1]) - 2)


class Recorder:
    """The master's sender: every datagram with its send time."""

    def __init__(self):
        self.sent = []

    def send(self, data):
        self.sent.append((time.monotonic(), bytes(data)))


class Probe(GloveMonitor):
    """The monitor, recording every frame it checks: (check number, frame index, fault,
    monotonic time)."""

    def __init__(self, config):
        super().__init__(config)
        self.checks = []
        self.lost_at = []

    def check(self, values, broken=0):
        fault = super().check(values, broken)
        self.checks.append((len(self.checks), index_of(values), fault, time.monotonic()))
        return fault

    def lost(self, detail):
        self.lost_at.append(time.monotonic())
        return super().lost(detail)


def replay_slave(sent, until):
    """The slave on the recorded datagrams, ticked every ms: [(t, target)]."""
    machine = SlaveMachine(SlaveConfig(watchdog=WATCHDOG), start=sent[0][0])
    out, i, t = [], 0, sent[0][0]
    while t < until:
        while i < len(sent) and sent[i][0] <= t:
            out.append((sent[i][0], machine.receive(sent[i][1], ("m", 1), sent[i][0])))
            i += 1
        out.append((t, machine.tick(t)))
        t += 0.001
    return out


def until(items, end_at):
    """The guarded glove's items up to the frame with index ``end_at``: a live glove never
    ends, and the emulator's end is a hangup the guard would try to reopen."""
    for item in items:
        yield item
        if isinstance(item, GloveFrame) and index_of(item.values) >= end_at:
            return


def run(tmp_path, url, *, during=None, faults=None, frames=None, end_at=N_FRAMES - 1, config=None):
    """Run the master on the emulator at ``url``; ``during(emulator, guard)`` runs alongside."""
    notices = []
    log_path = tmp_path / "master.jsonl"
    src = frames or script_frames()
    with GloveEmulator(src, rate=RATE, faults=faults, link=url) as emu:
        full = f"serial://{url}?rate={RATE:g}&timeout={TIMEOUT}"
        probe = Probe(config or HealthConfig())
        stop = threading.Event()
        guard = GuardedGlove(
            open_glove(full), lambda: open_glove(full), probe, backoff=(0.05, 0.2), stop=stop
        )
        side = threading.Thread(target=during, args=(emu, guard), daemon=True) if during else None
        if side:
            side.start()
        sender = Recorder()
        session = MasterSession(SENSOR_INDEX)
        loop = MasterLoop(recognize, session, sender)
        log = JsonLog(str(log_path))
        timer = threading.Timer(20.0, stop.set)  # a hung run fails instead of hanging
        timer.start()
        try:
            summary = run_master(
                until(guard, end_at),
                loop,
                log=log,
                stop=stop,
                speed=0,
                notice=lambda m: notices.append((time.monotonic(), m)),
            )
        finally:
            timer.cancel()
            log.close()
            guard.close()
        if side:
            side.join(5.0)
    events = read_jsonl(log_path)
    return Run(summary, sender.sent, notices, events, probe, guard)


@dataclass
class Run:
    summary: MasterSummary
    sent: list  # (send time, datagram)
    notices: list  # (time, message)
    events: list  # the master's JSON log
    probe: Probe
    guard: GuardedGlove


def check_safe_and_recovered(r, reason):
    """The common claims: one fault with the reason, silence, hold, no motion, recovery."""
    summary, sent, notices, events = r.summary, r.sent, r.notices, r.events
    assert not summary.interrupted, "the run hit the 20 s limit"
    kinds = [e["event"] for e in events if e["event"].startswith("glove")]
    assert kinds == ["glove_fault", "glove_ok", "glove_resumed"]
    fault = next(e for e in events if e["event"] == "glove_fault")
    assert fault["reason"] == reason and fault["state"] == "manipulation5"
    assert summary.glove_faults == 1
    (t_fault, m_fault), (t_ok, m_ok), (t_resume, _) = notices
    assert f"glove fault ({reason})" in m_fault and "the slave holds" in m_fault
    assert "show standby" in m_ok
    # Silence from the fault to the recovery: not one datagram.
    assert not [t for t, _ in sent if t_fault < t < t_ok]
    timeline = replay_slave(sent, sent[-1][0] + 0.01)
    before = [tg for t, tg in timeline if t <= t_fault]
    held = before[-1]
    assert held.state is SlaveState.MANIPULATION and held.manipulation is Dof.XT
    assert held.task.XT > 0  # the operator had moved XT
    window = [(t, tg) for t, tg in timeline if t_fault < t < t_resume]
    # The slave holds from one watchdog period after the master's last datagram ...
    last = max(t for t, _ in sent if t <= t_fault)
    if t_ok - last > WATCHDOG + 0.02:  # the silence outlasts the watchdog: the slave held
        assert all(tg.holding for t, tg in timeline if last + WATCHDOG + 0.002 < t < t_ok)
    else:
        # Only a burst explains a shorter silence: a busy machine held the reader back and
        # the frames queued on the pty came at once, as from a real glove's serial buffer.
        # The claims below (no datagram, nothing moves) hold either way.
        on = next(c for c in r.probe.checks if c[2] is not None)
        off = next(c for c in r.probe.checks if c[0] > on[0] and c[2] is None)
        assert off[3] - on[3] < 0.5 * (off[0] - on[0]) / RATE, "short silence, paced frames"
    # ... and nothing moves until standby, although the operator keeps moving XT: the
    # slave keeps its pose, or takes the last value the master sent before the fault
    # (the master may have moved a level in the frames before it fell silent).
    commanded = TaskPosition(**fault["task"])
    assert {(tg.state, tg.task) for _, tg in window} <= {
        (held.state, held.task),
        (held.state, commanded),
    }
    # Recovery: standby, then a new grasp and XT move the hand again.
    final = timeline[-1][1]
    assert (final.state, final.manipulation, final.holding) == (
        SlaveState.MANIPULATION,
        Dof.XT,
        False,
    )
    assert final.task.XT > 0
    assert summary.status.state.value == "manipulation5"
    return t_fault, t_ok


def frames_to(probe, reason, *, onset=F0, end=F1, lossy=False):
    """Frames from the fault's onset to its detection, and from its end to recovery, in
    the glove's frames (lost frames count: frame indices travel in the frames)."""
    where = (lambda c: c[1]) if lossy else (lambda c: c[0])
    on = next(c for c in probe.checks if c[2] is not None)
    off = next(c for c in probe.checks if c[0] > on[0] and c[2] is None)
    assert on[2].reason == reason
    return where(on) - onset + 1, where(off) - end + 1


FIGURES = {}


@pytest.fixture(scope="module", autouse=True)
def figures():
    yield
    if FIGURES:
        for name, value in sorted(FIGURES.items()):
            print(f"glove-fault {name}: {value}")


# -- frame-level faults -------------------------------------------------------------------


def test_frozen_glove(tmp_path):
    faults = Faults(freeze_after=F0, freeze_frames=F1 - F0)
    r = run(tmp_path, str(tmp_path / "g"), faults=faults)
    check_safe_and_recovered(r, "frozen")
    detect, recover = frames_to(r.probe, "frozen")
    # The first frozen frame repeats frame F0 - 1: 89 more make 90 identical in a row.
    assert detect == HealthConfig().frozen_frames - 1
    assert recover == HealthConfig().recover_frames
    FIGURES["frozen"] = (detect, recover)


@pytest.mark.parametrize(
    ("sensor", "rail", "jump"), [(12, 254, 64), (XT_SENSOR, 1, 64), (XT_SENSOR, 254, 253)]
)
def test_saturated_sensor(tmp_path, sensor, rail, jump):
    """A sensor jumps onto a rail: RingPIP (not used by XT), or XT's own joint. With the
    jump rule off (a jump above 253 counts cannot happen), the slow rule fires after
    rail_frames while the railed joint drives XT to the end of its range."""
    faults = Faults(rail_after=F0, rail_frames=F1 - F0, rail_value=rail, rail_sensor=sensor)
    r = run(tmp_path, str(tmp_path / "g"), faults=faults, config=HealthConfig(jump_counts=jump))
    check_safe_and_recovered(r, "saturated")
    name = "RingPIP" if sensor == 12 else "IndexMCP"
    detect, recover = frames_to(r.probe, "saturated")
    held = next(e for e in r.events if e["event"] == "glove_fault")["task"]["XT"]
    if jump < 253:
        assert f"{name} jumped to {rail}" in r.notices[0][1]
        assert detect == 1  # from about 125 counts to the rail in one frame
        assert 0 < held < 10  # where the operator had moved XT
    else:
        assert f"{name} at {rail} for 90 frames" in r.notices[0][1]
        assert detect == HealthConfig().rail_frames
        assert held == 15.0  # the end of XT's range
    assert recover == HealthConfig().recover_frames
    FIGURES[f"saturated {name} at {rail}, jump_counts={jump}"] = (detect, recover, held)


@pytest.mark.parametrize("kind", ["garbage", "drop", "zero", "sample_error"])
def test_corrupt_line(tmp_path, kind):
    faults = Faults(**{kind: 0.5}, from_frame=F0, to_frame=F1, seed=3)
    r = run(tmp_path, str(tmp_path / "g"), faults=faults)
    check_safe_and_recovered(r, "corrupt")
    detect, recover = frames_to(r.probe, "corrupt", lossy=True)
    # 10 broken frames among the last 90 (limit 9) at a 50 % fault rate: about 20 frames.
    assert 10 <= detect <= 45
    # The window must drain to 4 broken frames, then 45 clean frames follow.
    assert HealthConfig().recover_frames <= recover <= 90 + HealthConfig().recover_frames
    FIGURES[f"corrupt ({kind} 50 %)"] = (detect, recover)


def test_few_broken_frames_are_no_fault(tmp_path):
    """3 % of frames broken by zero bytes stays under the limit (one in ten): no fault."""
    src = script_frames(300)
    faults = Faults(zero=0.03, seed=5)
    r = run(tmp_path, str(tmp_path / "g"), faults=faults, frames=src, end_at=280)
    assert r.notices == [] and r.summary.glove_faults == 0
    assert r.guard.source.stats.resyncs > 5  # the faults did happen
    assert r.summary.status.state.value == "manipulation5"


# -- disconnects ----------------------------------------------------------------------------


def away(guard, since, seconds):
    """Whether the glove has been away ``seconds`` since ``since`` and the guard has found
    it so (at least one reopen refused). The outage's length is the scenario
    docs/reliability.md measures (a glove back after 0.5 s, 0.6 s, 0.4 s), so it stays;
    the refused reopen makes "refused while away" certain however late the guard runs."""
    return guard.attempts >= 1 and time.monotonic() - since >= seconds


def outage(start, end, seconds):
    """``start(emulator)`` once the glove has sent F0 frames (the operator is moving XT),
    ``end(emulator)`` once it has been away ``seconds`` and the guard has noticed."""

    def during(emu, guard):
        assert wait_until(lambda: emu.core.sent >= F0, STARTUP, interval=0.001)
        start(emu)
        during.at = time.monotonic()
        assert wait_until(lambda: away(guard, during.at, seconds), STARTUP)
        end(emu)
        during.back = time.monotonic()

    return during


def test_unplugged_and_replugged(tmp_path):
    during = outage(GloveEmulator.unplug, GloveEmulator.replug, 0.5)
    r = run(tmp_path, str(tmp_path / "g"), during=during)
    t_fault, t_ok = check_safe_and_recovered(r, "disconnected")
    assert "'e g'" in r.notices[0][1]
    assert r.guard.reopens >= 1 and r.guard.attempts >= 1  # refused while unplugged
    FIGURES["unplug: detect s"] = round(t_fault - during.at, 3)
    FIGURES["unplug: replug to recovery s"] = round(t_ok - during.back, 3)


def test_glove_switched_off_and_on(tmp_path):
    during = outage(GloveEmulator.mute, GloveEmulator.unmute, 0.6)
    r = run(tmp_path, str(tmp_path / "g"), during=during)
    t_fault, t_ok = check_safe_and_recovered(r, "disconnected")
    assert f"within {TIMEOUT:g} s" in r.notices[0][1]
    assert TIMEOUT - 0.05 <= t_fault - during.at <= TIMEOUT + 0.3
    FIGURES["mute: detect s"] = round(t_fault - during.at, 3)
    FIGURES["mute: unmute to recovery s"] = round(t_ok - during.back, 3)


def test_cable_pulled_and_port_back(tmp_path):
    """The pty goes away (the USB adapter is pulled) and a new one appears at the path."""
    link = str(tmp_path / "glove")
    src = script_frames()
    gap = 0.4

    def during(first, guard):
        first.wait(10.0)  # the first emulator hung up after F0 frames
        first.stop()
        during.at = time.monotonic()
        assert wait_until(lambda: away(guard, during.at, gap), STARTUP)
        during.second = GloveEmulator(src[F0:], rate=RATE, link=link).start()
        during.back = time.monotonic()

    faults = Faults(hangup_after=F0)
    try:
        r = run(tmp_path, link, during=during, faults=faults, frames=src)
    finally:
        if hasattr(during, "second"):
            during.second.stop()
    _, t_ok = check_safe_and_recovered(r, "disconnected")
    assert r.guard.reopens == 1 and r.guard.attempts >= 1
    FIGURES["hangup: port back to recovery s"] = round(t_ok - during.back, 3)


# -- the monitor alone ------------------------------------------------------------------------


def test_monitor_thresholds_and_hysteresis():
    cfg = HealthConfig(frozen_frames=10, rail_frames=10, corrupt_window=20, corrupt_limit=3,
                       recover_frames=8)  # fmt: skip
    m = GloveMonitor(cfg)
    rng = np.random.default_rng(0)

    def noisy():
        return rng.integers(100, 150, 22).astype(np.uint8)

    assert all(m.check(noisy()) is None for _ in range(30))
    still = noisy()
    results = [m.check(still) for _ in range(10)]
    assert results[:9] == [None] * 9 and results[9].reason == "frozen"
    # Half the threshold again (5 identical frames) keeps the fault: no flapping.
    for _ in range(3):
        m.check(noisy())
        for _ in range(5):
            assert m.check(still) is not None
    assert [m.check(noisy()) is None for _ in range(8)] == [False] * 7 + [True]
    # Broken frames: 4 in the window is over the limit of 3.
    assert [m.check(noisy(), broken=1) is None for _ in range(4)] == [True] * 3 + [False]
    assert m.fault.reason == "corrupt" and m.faults == 2
    assert m.lost("gone").reason == "disconnected" and m.faults == 2  # still the same fault


def test_monitor_rails_slow_and_sudden():
    m = GloveMonitor(HealthConfig(rail_frames=10, recover_frames=6))
    rng = np.random.default_rng(1)
    frame = rng.integers(100, 150, 22).astype(np.uint8)

    def with_sensor(value):
        f = rng.integers(100, 150, 22).astype(np.uint8)
        f[3] = value
        return f

    # Flexing up to the rail is allowed for rail_frames - 1 frames, then it is a fault.
    for v in range(200, 254, 10):
        assert m.check(with_sensor(v)) is None
    results = [m.check(with_sensor(254)) for _ in range(10)]
    assert results[:9] == [None] * 9 and results[9].detail == "sensor ThumbAb at 254 for 10 frames"
    m = GloveMonitor(HealthConfig(rail_frames=10, recover_frames=6))
    assert m.check(frame) is None
    fault = m.check(with_sensor(1))  # 100+ counts to the rail in one frame
    assert fault.detail == "sensor ThumbAb jumped to 1"
    # Suspect while it stays on the rail, however long the recovery window.
    assert all(m.check(with_sensor(1)) is not None for _ in range(30))
    assert [m.check(with_sensor(60)) is None for _ in range(6)] == [False] * 5 + [True]


@pytest.mark.parametrize("frozen", [2, 3, 4, 5])
def test_monitor_recovers_from_short_frozen_thresholds(frozen):
    """The recovery bar (half the threshold) is at least 2 identical frames: with
    frozen_frames of 2 or 3 it halved to 1, which every frame meets, so it never cleared."""
    m = GloveMonitor(HealthConfig(frozen_frames=frozen, recover_frames=3))
    rng = np.random.default_rng(frozen)
    still = rng.integers(100, 150, 22).astype(np.uint8)
    got = [m.check(still) for _ in range(frozen)]
    assert got[:-1] == [None] * (frozen - 1) and got[-1].reason == "frozen"
    clear = [m.check(rng.integers(100, 150, 22).astype(np.uint8)) is None for _ in range(3)]
    assert clear == [False, False, True] and m.faults == 1


class Dropping(GloveSource):
    """``frames`` frames of jitter, then a disconnect."""

    def __init__(self, frames=5, sensors=22, rate=90.0, seed=0):
        super().__init__("test://", sensors, rate)
        self.left = frames
        self.rng = np.random.default_rng(seed)

    def _read(self):
        if self.left == 0:
            raise GloveDisconnected("test://: no data for 0.3 s")
        self.left -= 1
        return GloveFrame(0.0, self.rng.integers(100, 150, self.sensors).astype(np.uint8))


class Restarts(GloveMonitor):
    def __init__(self):
        self.restarts = 0
        super().__init__(HealthConfig(recover_frames=2))

    def restart(self):
        self.restarts += 1
        super().restart()


def test_guard_tells_each_reopen_failure_once_and_restarts_the_monitor_once():
    failures = iter(
        [GloveDisconnected("port gone")] * 3
        + [Dropping(sensors=18)] * 2
        + [GloveDisconnected("port gone")]
    )

    def reopen():
        item = next(failures, None)
        if item is None:
            return Dropping(frames=3, seed=1)
        if isinstance(item, Exception):
            raise item
        return item

    notices = []
    monitor = Restarts()
    with GuardedGlove(
        Dropping(), reopen, monitor, backoff=(0.001, 0.002), notice=notices.append
    ) as guard:
        items = []
        for item in guard:
            items.append(item)
            if isinstance(item, GloveFault) and guard.reopens == 1:
                guard.stop.set()  # the second disconnect: enough
    assert notices == [
        "glove reopen failed, retrying: port gone",
        "glove reopen failed, retrying: reopened glove has 18 sensors at 90 Hz, was 22 at 90 Hz",
    ]
    assert (guard.reopens, guard.attempts, guard.last_error) == (1, 6, "port gone")
    kinds = [type(i).__name__ for i in items]
    # two jittering frames clear the fault (recover_frames=2); the third frame, then the
    # second disconnect
    assert kinds == ["GloveFrame"] * 5 + ["GloveFault", "GloveRecovered"] + ["GloveFrame"] * 2 + [
        "GloveFault"
    ]
    # once at construction, once per disconnect (in lost), not again on reopen
    assert monitor.restarts == 1 + 2
    assert guard.source.closed


def test_guard_without_reopen_ends_after_a_disconnect(tmp_path):
    with GloveEmulator(script_frames(40), rate=RATE, faults=Faults(mute_after=30)) as emu:
        src = open_glove(f"serial://{emu.port}?rate={RATE:g}&timeout={TIMEOUT}")
        with src:
            items = list(GuardedGlove(src))
    assert len(items) == 31 and isinstance(items[-1], GloveFault)
    assert items[-1].reason == "disconnected"
    assert all(isinstance(i, GloveFrame) for i in items[:-1])
    assert not any(isinstance(i, GloveRecovered) for i in items)


# -- the command line -------------------------------------------------------------------------


def test_master_command_says_why_and_reconnects(tmp_path, udp_listener):
    """``handyman master`` on a live glove: each fault and recovery is one stderr line, and
    so is the first failure to reopen the port after the disconnect."""
    link = str(tmp_path / "glove")
    log = tmp_path / "master.jsonl"
    faults = Faults(freeze_after=F0, freeze_frames=F1 - F0)
    # Something listens where the master sends: to a port where nothing does, the master
    # would (rightly) also warn that nothing is listening; here only the glove speaks.
    slave = udp_listener
    with GloveEmulator(script_frames(300), rate=RATE, faults=faults, link=link) as emu:
        proc = subprocess.Popen(
            [sys.executable, "-m", "handyman", "master", "--glove",
             f"serial://{link}?rate={RATE:g}&timeout={TIMEOUT}", "--slave",
             f"udp://127.0.0.1:{slave.getsockname()[1]}", "--log", str(log)],
            stderr=subprocess.PIPE,
            text=True,
        )  # fmt: skip
        received: list[str] = []
        reader = threading.Thread(target=lambda: received.extend(proc.stderr), daemon=True)
        reader.start()
        try:
            # The master's start-up (interpreter, imports) is not the glove's to wait on: on a
            # loaded machine it alone can take most of 20 s. Streaming begins at its ``S``.
            def started():
                assert proc.poll() is None, "the master ended before streaming"
                return emu.core.streaming or emu.finished.is_set()

            assert wait_until(started, STARTUP, interval=0.05), "master never started"
            assert emu.wait(20.0)  # the source ended: the port closed

            def retrying():
                assert proc.poll() is None, "the master ended before retrying"
                return any("glove reopen failed" in line for line in received)

            assert wait_until(retrying, 20.0, interval=0.05)
            proc.send_signal(signal.SIGTERM)  # it would keep trying to reopen the port
            code = proc.wait(20.0)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait(5.0)
            reader.join(5.0)
            proc.stderr.close()
    err = "".join(received)
    lines = err.splitlines()
    assert code == 130, err
    assert lines[0] == (
        "handyman: master: glove fault (frozen): 90 identical frames in a row; "
        "sending nothing: the slave holds"
    )
    assert lines[1].startswith("handyman: master: glove healthy again after ")
    assert lines[1].endswith("(frozen): show standby to resume")
    lost = next(i for i, line in enumerate(lines) if "glove fault (disconnected): " in line)
    # each distinct reopen error told once, however many attempts fail before the signal
    retries = lines[lost + 1 : -1]
    assert retries and len(set(retries)) == len(retries)
    assert all(r.startswith("handyman: master: glove reopen failed, retrying: ") for r in retries)
    assert lines[-1].endswith("(interrupted), 2 glove faults")
    assert "Traceback" not in err
    final = read_jsonl(log)[-1]
    assert final["event"] == "final" and final["stats"]["glove_faults"] == 2


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 300))
def test_monitor_properties(seed, n):
    """A jittering glove off the rails is never faulty; whatever came before, 90 identical
    frames are a frozen glove, and 45 jittering frames after them clear it."""
    rng = np.random.default_rng(seed)
    m = GloveMonitor()
    for _ in range(n):
        assert m.check(rng.integers(RAW_MIN + 1, RAW_MAX, 22).astype(np.uint8)) is None
    still = rng.integers(RAW_MIN + 1, RAW_MAX, 22).astype(np.uint8)
    got = [m.check(still) for _ in range(90)]
    assert got[:89] == [None] * 89 and got[89].reason == "frozen"
    clear = [m.check(rng.integers(RAW_MIN + 1, RAW_MAX, 22).astype(np.uint8)) for _ in range(45)]
    assert [f is None for f in clear] == [False] * 44 + [True]
