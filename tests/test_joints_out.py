"""``handyman slave --joints-out``: the joint-target record, its destinations, the stream's
rate limit and hold-still records, and a real driver process following a live slave."""

from __future__ import annotations

import importlib.util
import itertools
import json
import math
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from _helpers import closed_udp_port, wait_until
from handyman.cli import main
from handyman.core.hand.controller import Phase
from handyman.core.joints import (
    SCHEMA_VERSION,
    JointTargets,
    RecordKind,
    decode_joints,
    encode_joints,
)
from handyman.core.link.codec import StateWord, encode
from handyman.core.master.machine import MasterState, MasterStatus
from handyman.core.slave import SlaveState, TaskTarget
from handyman.core.vocabulary import Dof, Mode, TaskPosition
from handyman.edges.joints import (
    BURST,
    JointsStats,
    JointsStream,
    JointsURL,
    LineJointsSink,
    SinkKind,
    UdpJointsSink,
    parse_joints_url,
)
from handyman.edges.net.udp import UdpSender
from handyman.errors import CodecError, LinkError
from link_script import SlaveProcess

EXAMPLE = Path(__file__).parents[1] / "examples" / "joint_driver.py"
WAIT = 30.0  # s: bounds every wait on a process (a slave with MuJoCo starts in ~1 s)
# Not importorskip: importing mujoco before SimRobot picks the headless GL backend would
# bind it to a display this machine does not have.
needs_sim = pytest.mark.skipif(
    importlib.util.find_spec("mujoco") is None, reason="needs the sim extra (MuJoCo)"
)

# -- the record ----------------------------------------------------------------------------

names = st.lists(st.text(min_size=1, max_size=12), min_size=1, max_size=24, unique=True)
finite = st.floats(allow_nan=False, allow_infinity=False)


@st.composite
def records(draw) -> JointTargets:
    joint_names = tuple(draw(names))
    return JointTargets(
        kind=draw(st.sampled_from(RecordKind)),
        seq=draw(st.integers(0, 2**63)),
        t=draw(finite),
        state=draw(st.sampled_from(SlaveState)),
        mode=draw(st.none() | st.sampled_from(Mode)),
        manipulation=draw(st.none() | st.sampled_from(Dof)),
        phase=draw(st.none() | st.sampled_from(Phase)),
        holding=draw(st.booleans()),
        link_lost=draw(st.booleans()),
        names=joint_names,
        q=tuple(draw(st.lists(finite, min_size=len(joint_names), max_size=len(joint_names)))),
    )


@given(records())
def test_a_record_survives_its_json(record):
    text = encode_joints(record)
    assert "\n" not in text  # one line: a datagram or a JSON line
    assert decode_joints(text) == record
    assert decode_joints(text.encode()) == record
    obj = json.loads(text)
    assert obj["v"] == SCHEMA_VERSION and list(obj["joints"]) == list(record.names)


@given(st.text(max_size=200) | st.binary(max_size=200))
def test_decoding_anything_is_a_record_or_a_codec_error(data):
    try:
        decode_joints(data)
    except CodecError as exc:
        assert "\n" not in str(exc) and str(exc).startswith("joint targets: ")


def _record(**change) -> dict:
    base = JointTargets(
        RecordKind.TARGETS, 3, 1.5, SlaveState.GRASP, Mode.THREE, None, Phase.CLOSE,
        False, False, ("a", "b"), (0.1, -0.2),
    )  # fmt: skip
    obj = json.loads(encode_joints(base))
    obj.update(change)
    return obj


@pytest.mark.parametrize(
    "change, message",
    [
        ({"v": 2}, "schema version 2; this reader knows 1"),
        ({"v": True}, "field 'v': expected an integer, got True"),
        ({"seq": -1}, "field 'seq': expected an integer >= 0, got -1"),
        ({"t": "soon"}, "field 't': expected a number of seconds, got 'soon'"),
        ({"state": "dancing"}, "field 'state': expected one of 'standby', 'grasp'"),
        ({"mode": "4"}, "field 'mode': expected one of '2', '3', '5', 'pistol' or null, got '4'"),
        ({"holding": 1}, "field 'holding': expected true or false, got 1"),
        ({"joints": [0.1]}, "field 'joints': expected an object of joint name: radians"),
        ({"joints": {"a": "x"}}, "joint 'a': expected a finite number of radians, got 'x'"),
        ({"joints": {"a": 1e400}}, "joint 'a': expected a finite number of radians, got inf"),
    ],
)
def test_a_bad_record_is_named_in_one_line(change, message):
    with pytest.raises(CodecError, match=r"^joint targets: ") as exc:
        decode_joints(json.dumps(_record(**change)))
    assert message in str(exc.value)


def test_a_record_without_a_field_says_which():
    obj = _record()
    del obj["link_lost"]
    with pytest.raises(CodecError, match="no field 'link_lost'"):
        decode_joints(json.dumps(obj))


def test_encoding_refuses_what_json_cannot_carry():
    bad = JointTargets(
        RecordKind.TARGETS, 0, 0.0, SlaveState.STANDBY, None, None, None, False, False,
        ("a",), (math.nan,),
    )  # fmt: skip
    with pytest.raises(CodecError, match="not finite"):
        encode_joints(bad)
    with pytest.raises(CodecError, match="repeats"):
        encode_joints(JointTargets(**{**bad.__dict__, "names": ("a", "a"), "q": (0.0, 0.0)}))


# -- destinations ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "text, url",
    [
        ("udp://127.0.0.1:9870", JointsURL(SinkKind.UDP, address=("127.0.0.1", 9870))),
        ("udp://:9870", JointsURL(SinkKind.UDP, address=("127.0.0.1", 9870))),
        ("udp://localhost:7", JointsURL(SinkKind.UDP, address=("127.0.0.1", 7))),
        ("file:out.jsonl", JointsURL(SinkKind.FILE, path="out.jsonl")),
        ("file:///tmp/x.jsonl", JointsURL(SinkKind.FILE, path="/tmp/x.jsonl")),
        ("-", JointsURL(SinkKind.STDOUT)),
        ("stdout:", JointsURL(SinkKind.STDOUT)),
    ],
)
def test_destinations(text, url):
    assert parse_joints_url(text) == url


@pytest.mark.parametrize(
    "text, problem",
    [
        ("tcp://127.0.0.1:5", "expected udp://HOST:PORT, file:PATH, or - for standard output"),
        ("out.jsonl", "expected udp://HOST:PORT, file:PATH"),
        ("udp://127.0.0.1", "no port"),
        ("udp://127.0.0.1:0", "port 0: the driver's port must be given"),
        ("udp://127.0.0.1:70000", "port must be a number in 0..65535"),
        ("udp://127.0.0.1:5/x", "expected udp://HOST:PORT"),
        ("udp://no-such-host.invalid:5", "unknown host 'no-such-host.invalid'"),
        ("file:", "no file name"),
        ("file://", "no file name"),
    ],
)
def test_a_bad_destination_names_the_option_and_the_problem(text, problem):
    with pytest.raises(LinkError) as exc:
        parse_joints_url(text)
    assert str(exc.value).startswith(f"--joints-out {text!r}: ") and problem in str(exc.value)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--joints-out", "ftp://x"], "argument --joints-out: 'ftp://x': expected udp://HOST"),
        (["--joints-out", "-"], "--joints-out needs --robot sim"),
        (["--robot", "sim", "--joints-out", "-", "--log", "-"], "both would write to standard"),
        (["--robot", "sim", "--joints-out", "-", "--joints-rate", "1001"], "tick rate (1000 Hz)"),
        (["--robot", "sim", "--joints-out", "-", "--joints-rate", "0"], "a rate in Hz > 0"),
        (["--robot", "sim", "--joints-out", "-", "--joints-rate", "nan"], "a rate in Hz > 0"),
        (["--robot", "sim", "--joints-out", "-", "--joints-rate", "fast"], "not a number"),
        (["--joints-rate", "50"], "--joints-rate goes with --joints-out"),
        (["--joints-rate", "100"], "--joints-rate goes with --joints-out"),
        (["--robot", "sim", "--log", "x.jsonl", "--joints-out", "file:x.jsonl"], "also the --log"),
    ],
)
def test_slave_refuses_joint_options_that_cannot_work(capsys, argv, message):
    with pytest.raises(SystemExit) as exc:
        main(["slave", "--listen", "udp://127.0.0.1:0", *argv])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and message in err and len(err.strip().splitlines()) == 1


def test_an_existing_file_is_kept_without_force(tmp_path, capsys):
    out = tmp_path / "joints.jsonl"
    out.write_text("keep\n")
    code = main(["slave", "--robot", "sim", "--joints-out", f"file:{out}", "--idle-exit", "0.1"])
    assert code != 0 and "exists" in capsys.readouterr().err
    assert out.read_text() == "keep\n"


def test_the_line_sink_writes_every_line_and_closes_once(tmp_path):
    path = tmp_path / "lines.jsonl"
    stats = JointsStats()
    sink = LineJointsSink(path.open("w"), own=True, name=str(path))
    for i in range(50):
        sink.send(json.dumps({"i": i}), stats)
    sink.close()
    sink.close()
    assert [json.loads(x)["i"] for x in path.read_text().splitlines()] == list(range(50))
    assert stats.dropped == 0


def test_a_driver_that_is_not_listening_is_counted_and_never_stops_the_stream():
    stats = JointsStats()
    with UdpJointsSink(("127.0.0.1", closed_udp_port())) as sink:
        # The host's "port unreachable" answers a datagram and fails a later send.
        assert wait_until(lambda: sink.send("{}", stats) or stats.unreachable > 0)
    assert stats.failed == 0 and stats.dropped == 0


# -- the stream, in process ------------------------------------------------------------------


class ListSink:
    def __init__(self) -> None:
        self.texts: list[str] = []
        self.closed = 0

    def send(self, text: str, stats: JointsStats) -> None:
        self.texts.append(text)

    def close(self) -> None:
        self.closed += 1

    @property
    def records(self) -> list[JointTargets]:
        return [decode_joints(x) for x in self.texts]


def _target(state: SlaveState, *, link_lost: bool = False) -> TaskTarget:
    held = state in (SlaveState.GRASP, SlaveState.MANIPULATION)
    mode = None if state is SlaveState.STANDBY else Mode.THREE
    return TaskTarget(state, mode, None, held, TaskPosition.ZERO, link_lost, link_lost)


class FakeClock:
    def __init__(self, step: float = 0.0) -> None:
        self.now = 0.0
        self.step = step  # added on every reading

    def __call__(self) -> float:
        self.now += self.step
        return self.now


@needs_sim
def test_the_stream_holds_still_when_the_link_is_lost_and_ends_with_a_final_record():
    from handyman.edges.mujoco.sim import SimRobot

    sink, clock = ListSink(), FakeClock()
    with SimRobot(present=False, step_budget=None) as sim:  # no wall-time budget: all ticks
        stream = JointsStream(sim, sink, rate=100.0, clock=clock)
        for i in range(1, 31):  # 0.3 s of grasp: the approach moves the fingers
            clock.now = i * 0.01
            stream.update(_target(SlaveState.GRASP), clock.now)
        moving = sink.records
        for i in range(31, 61):  # the watchdog fired: 0.3 s of link loss
            clock.now = i * 0.01
            stream.update(_target(SlaveState.GRASP, link_lost=True), clock.now)
        stream.close()
        stream.close()
        names = sim.joint_names
    got = sink.records
    assert sink.closed == 1
    assert [r.seq for r in got] == list(range(len(got)))
    assert [r.t for r in got] == sorted({r.t for r in got})  # increasing
    assert all(r.names == names for r in got) and len(names) == 15
    assert len(moving) >= 29 and len({r.q for r in moving}) > 20  # the approach moved them
    assert all(r.state is SlaveState.GRASP and not r.link_lost for r in moving)
    lost = got[len(moving) :]
    assert all(r.link_lost and r.holding and r.phase is moving[-1].phase for r in lost[:-1])
    assert len(lost) >= 30 and len({r.q for r in lost}) == 1  # held: the same targets
    final = got[-1]
    assert final.kind is RecordKind.FINAL and final.holding and final.q == lost[0].q
    assert [r.kind for r in got[:-1]] == [RecordKind.TARGETS] * (len(got) - 1)


@needs_sim
def test_the_wall_clock_caps_what_leaves_when_the_simulation_catches_up():
    from handyman.edges.mujoco.sim import SimRobot

    sink, clock = ListSink(), FakeClock()
    with SimRobot(present=False, step_budget=None) as sim:
        stream = JointsStream(sim, sink, rate=100.0, clock=clock)
        stream.update(_target(SlaveState.STANDBY), 0.2)  # 0.2 s at once: 20 records due
        assert len(sink.texts) == BURST and stream.stats.limited == 20 - BURST
        clock.now = 0.05  # 50 ms later, 20 more due at once: the bucket holds only BURST
        stream.update(_target(SlaveState.STANDBY), 0.4)
        assert len(sink.texts) == 2 * BURST
        clock.now = 1.0  # a pause fills the bucket again
        for i in range(1, 101):  # then in step with the wall clock: every one leaves
            clock.now = 1.0 + i * 0.01
            stream.update(_target(SlaveState.STANDBY), 0.4 + i * 0.01)
        assert len(sink.texts) == 2 * BURST + 100
        times = [r.t for r in sink.records]
        assert min(b - a for a, b in itertools.pairwise(times)) >= 0.01 - 1e-6
        stream.close()


@needs_sim
def test_a_rate_that_does_not_divide_the_tick_is_rounded_up_to_whole_ticks():
    from handyman.edges.mujoco.sim import SimRobot

    sink = ListSink()
    with SimRobot(present=False, step_budget=None) as sim:
        # A wall clock a second further on every reading: the bucket is always full.
        stream = JointsStream(sim, sink, rate=300.0, clock=FakeClock(step=1.0))
        stream.update(_target(SlaveState.STANDBY), 0.1)
        stream.close()
    times = [r.t for r in sink.records[:-1]]
    gaps = {round(b - a, 6) for a, b in itertools.pairwise(times)}
    assert gaps == {0.004}  # 3.33 ms → 4 ticks (250 Hz): never faster than asked


@needs_sim
def test_on_stdout_the_slave_writes_only_the_records(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "handyman", "slave", "--listen", "udp://127.0.0.1:0",
         "--robot", "sim", "--joints-out", "-", "--idle-exit", "0.5",
         "--log", str(tmp_path / "slave.jsonl")],
        capture_output=True, text=True, timeout=WAIT,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    got = [decode_joints(line) for line in out.stdout.splitlines()]
    assert len(got) >= 10 and [r.seq for r in got] == list(range(len(got)))
    assert [r.kind for r in got] == [RecordKind.TARGETS] * (len(got) - 1) + [RecordKind.FINAL]
    # No master ever spoke: the slave is not in step, the hand holds the standby pose.
    assert all(r.state is SlaveState.STANDBY and r.holding for r in got[1:])
    assert f"joint targets to standard output: {len(got)} records" in out.stderr


# -- a driver process following a live slave -------------------------------------------------


class Lines:
    """A process's standard output, read line by line with a deadline (never a sleep)."""

    def __init__(self, proc: subprocess.Popen) -> None:
        self.proc = proc
        self.lines: list[dict] = []

    def until(self, done, limit: int = 2000) -> list[dict]:
        """Read JSON lines until ``done(lines)``, EOF, ``limit`` lines or :data:`WAIT` s."""
        deadline = time.monotonic() + WAIT
        while not done(self.lines) and len(self.lines) < limit:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self.proc.stdout], [], [], left)[0]:
                break
            line = self.proc.stdout.readline()
            if not line:
                break
            self.lines.append(json.loads(line))
        return self.lines


def _driver(*extra: str) -> tuple[subprocess.Popen, int]:
    proc = subprocess.Popen(
        [sys.executable, str(EXAMPLE), "--listen", "udp://127.0.0.1:0", *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    ready = proc.stderr.readline()
    assert ready.startswith("joint_driver: listening on udp://127.0.0.1:"), ready
    return proc, int(ready.rsplit(":", 1)[1])


def _reap(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.kill()
    proc.wait(WAIT)
    for pipe in (proc.stdout, proc.stderr):
        if pipe is not None:
            pipe.close()


GRASP3 = bytes((encode(StateWord(MasterStatus(MasterState.GRASP3))),))
RATE = 50.0  # records/s: 20 controller ticks apart, so the rate is not the tick's


@needs_sim
def test_a_driver_process_follows_the_slave_and_sees_it_hold_after_the_link_goes_silent(
    tmp_path,
):
    from handyman.edges.mujoco.sim import SimRobot

    with SimRobot(present=False) as sim:
        names = list(sim.joint_names)  # what the shipped MJCF calls them
    driver, port = _driver("--until-final", "--stale", "5")
    try:
        # A watchdog of 1 s: a master thread starved on a busy machine is not the silence
        # this test makes.
        with SlaveProcess(
            tmp_path / "slave.jsonl", "--robot", "sim", "--watchdog", "1",
            "--joints-out", f"udp://127.0.0.1:{port}", "--joints-rate", f"{RATE:g}",
        ) as slave:  # fmt: skip
            out = Lines(driver)
            with UdpSender(slave.address) as master:
                # A master's grasp3 word at its 90 Hz for 0.3 s (the pacing is the
                # scenario, not a wait): the approach moves the fingers; then silence.
                for _ in range(27):
                    master.send(GRASP3)
                    time.sleep(1 / 90)

            def held_a_while(lines: list[dict]) -> bool:
                grasped = [r for r in lines if r.get("state") == "grasp"]
                return len([r for r in grasped if r["link_lost"]]) >= 10

            assert held_a_while(out.until(held_a_while)), out.lines[-3:]
            slave.proc.send_signal(signal.SIGTERM)
            assert slave.wait() == 0
            lines = out.until(lambda x: bool(x) and x[-1].get("kind") == "final")
            assert driver.wait(WAIT) == 0  # --until-final: it exits on the final record
        assert "joint targets to udp://127.0.0.1:" in slave.stderr
    finally:
        _reap(driver)
    records = [r for r in lines if r["event"] == "record"]
    assert all(list(r["targets"]) == names for r in records)
    seqs, times = [r["seq"] for r in records], [r["t"] for r in records[:-1]]
    assert seqs == sorted(set(seqs)) and times == sorted(set(times))  # in order, increasing
    assert records[-1]["t"] >= times[-1]  # the final record: the targets held at the end
    # The rate limit: never two records closer than 1/RATE s of the slave's time.
    assert min(b - a for a, b in itertools.pairwise(times)) >= 1 / RATE - 1e-6
    assert records[-1]["lost"] <= 2  # loopback: hardly any datagram lost, if one
    grasp = [r for r in records if r["state"] == "grasp"]
    moving = [r for r in grasp if not r["link_lost"]]
    assert len({json.dumps(r["targets"]) for r in moving}) >= 5  # it moved while commanded
    lost_at = next(i for i, r in enumerate(records) if r["state"] == "grasp" and r["link_lost"])
    after = records[lost_at:]
    assert all(r["link_lost"] and r["holding"] for r in after)
    assert len({json.dumps(r["targets"]) for r in after}) == 1  # no new motion, ever
    assert after[-1]["kind"] == "final" and after[-1]["targets"] == after[0]["targets"]
    # The driver's low-pass settles on the held targets.
    last = after[-1]
    assert all(abs(last["position"][n] - last["targets"][n]) < 1e-3 for n in names)


def test_the_driver_says_when_the_stream_goes_stale_and_holds():
    driver, port = _driver("--stale", "0.2")
    try:
        out = Lines(driver)
        base = _record()
        with UdpSender(("127.0.0.1", port)) as tx:
            for seq in (0, 1, 3):  # 2 is lost on the way
                tx.send(json.dumps({**base, "seq": seq, "t": seq * 0.01}).encode())
            tx.send(b"not json")  # ignored, with a line on stderr
            out.until(lambda x: any(e["event"] == "stale" for e in x))
            tx.send(json.dumps({**base, "seq": 4, "t": 0.04}).encode())
            out.until(lambda x: x[-1]["event"] == "record" and x[-1]["seq"] == 4)
        driver.send_signal(signal.SIGTERM)
        assert driver.wait(WAIT) == 0
        err = driver.stderr.read()
    finally:
        _reap(driver)
    events = [(e["event"], e.get("seq")) for e in out.lines]
    assert events == [
        ("record", 0), ("record", 1), ("record", 3), ("stale", None), ("resumed", 4),
        ("record", 4),
    ]  # fmt: skip
    assert out.lines[2]["lost"] == 1
    assert "ignored a datagram: joint targets: not JSON" in err
