"""``handyman demo``: the whole system end to end on one machine, and a report of what it did.

1. The **slave** starts as its own process, the real ``handyman slave`` command, listening
   on ``udp://127.0.0.1:0`` (a free port, read from its first line on standard error) and
   driving the MuJoCo hand (``--robot sim``), writing its JSON-lines log and key-moment
   snapshots.
2. The **master** runs here, through the real master path
   (:func:`handyman.edges.loops.runner.run_master`: glove source, feature extractor, recogniser,
   TaskMan master, displacement processor, one-byte link schedule, UDP socket, JSON-lines
   log), fed by the virtual operator (``sim://session`` by default) at ``speed`` times
   real time.
3. When the master's source has ended (and its tail of no-gesture frames is sent), the
   slave's log is read until it shows the master's final state (bounded), then the slave
   is stopped with SIGTERM and writes its final line.
4. Both logs are read back; the same recording is also run offline through the other
   recogniser, so the report can put fuzzy and the command algorithm side by side on the
   same frames; :mod:`handyman.apps.report` writes the folder.

Timing: the slave's clock (and the simulated hand, which follows it) is wall-clock time,
so with ``speed = 2`` the operator's 49 s session plays in about 25 s and the hand moves
twice as fast as the operator's glove did. Per-frame latencies are measured here around
the master's per-frame path, on the wall clock.

The slave's events carry seconds since the slave started; they are put on the master's
frames by wall clock (both processes read the same monotonic clock; the slave's start is
taken when its "listening" line arrives, a few milliseconds after it).
"""

from __future__ import annotations

import importlib.util
import json
import os
import queue
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..core.gestures import MASTER_STATES
from ..core.master.guard import GuardConfig, GuardEvent
from ..core.master.pipeline import MasterPipeline
from ..core.recognizers import ENGINES, make_recognizer
from ..edges.loops.runner import MasterLoop
from ..edges.net.auth import DATAGRAM_SIZE
from ..errors import HandymanError
from .experiments import Trace, TraceRecorder, trace_master

if TYPE_CHECKING:
    from ..core.frame import GloveFrame
    from ..core.gestures import GestureLibrary
    from ..core.link.transport import Sender
    from ..core.master.session import MasterFrame
    from ..edges.glove.recording import Recording

__all__ = [
    "DEFAULT_SPEED",
    "MISSED_SHOWN",
    "DemoConfig",
    "DemoRun",
    "default_robot",
    "missed_frames",
    "read_log",
    "run_demo",
]

#: Default replay speed: the 49 s session in about 25 s, well inside a minute on 2 cores.
DEFAULT_SPEED = 2.0
_LISTENING = "handyman: slave: listening on "
_SLAVE_START_TIMEOUT = 30.0  # s; MuJoCo's first import can take a few seconds
_SLAVE_STOP_TIMEOUT = 20.0  # s for the final snapshot and log line after SIGTERM
_SETTLE = 0.5  # s of wall time the hand gets to finish its last motion before SIGTERM
_CATCH_UP_TIMEOUT = 15.0  # s the slave gets to reach the master's final state (a busy machine)
_CATCH_UP_POLL = 0.05  # s between reads of the slave's log while waiting for that

#: ``progress(message)``: one line of progress.
Progress = Callable[[str], None]


def default_robot() -> str:
    """``"sim"`` when MuJoCo can be imported, else ``"none"``."""
    return "sim" if importlib.util.find_spec("mujoco") is not None else "none"


@dataclass(frozen=True)
class DemoConfig:
    """What the demo runs.

    Attributes:
        out: the report folder.
        scenario: a built-in scenario name or a scenario ``.toml`` path.
        engine: the master's recogniser (``fuzzy`` or ``command``).
        subject: virtual operator subject (0..11).
        seed: the session's seed.
        mode: finger mode (2, 3, 5).
        speed: replay speed of the glove source (1 = real time).
        robot: the slave's ``--robot`` (``sim`` or ``none``).
        idle_exit: the slave's ``--idle-exit``: a safety net should this process die.
        fit: the simulated glove's misfit factor (``sim://...&fit=``; 1 = as built in).
        library: a user gesture library for the master's recogniser (``handyman
            calibrate``), None for the shipped one. The virtual operator performs the
            shipped gestures either way.
        auth: run the link in authenticated mode (a fresh key for this run only).
        guard: the master's guard (live and offline runs alike).
    """

    out: Path = Path("handyman-demo")
    scenario: str = "session"
    engine: str = "fuzzy"
    subject: int = 0
    seed: int = 0
    mode: int = 3
    speed: float = DEFAULT_SPEED
    robot: str = "sim"
    idle_exit: float = 30.0
    fit: float = 1.0
    library: str | None = None
    auth: bool = False
    guard: GuardConfig = field(default_factory=GuardConfig)

    @property
    def url(self) -> str:
        """The glove source."""
        fit = f"&fit={self.fit:g}" if self.fit != 1.0 else ""
        return (
            f"sim://{self.scenario}?seed={self.seed}&subject={self.subject}&mode={self.mode}{fit}"
        )

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "out": str(self.out),
            "scenario": self.scenario,
            "engine": self.engine,
            "subject": self.subject,
            "seed": self.seed,
            "mode": self.mode,
            "speed": self.speed,
            "robot": self.robot,
            "url": self.url,
            "fit": self.fit,
            "library": self.library,
            "auth": self.auth,
            "guard": self.guard.as_dict(),
        }


@dataclass
class DemoRun:
    """Everything the demo measured (the report's input).

    Attributes:
        config: what ran.
        recording: the glove frames the master read.
        trace: the live master run, frame by frame.
        offline: the same frames through each recogniser offline (:func:`trace_master`).
        master_events, slave_events: the two JSON-lines logs.
        send_wall: (n,) monotonic time at which each frame's byte was sent.
        slave_start: monotonic time of the slave's start.
        snapshots: the slave's snapshot PNGs (paths in the report folder), in order.
        timings: wall-clock seconds of the phases.
        slave_stderr: what the slave printed.
        library: the master's gesture library.
    """

    config: DemoConfig
    recording: Recording
    trace: Trace
    offline: dict[str, Trace]
    master_events: list[dict[str, Any]]
    slave_events: list[dict[str, Any]]
    send_wall: np.ndarray
    slave_start: float
    snapshots: list[Path] = field(default_factory=list)
    timings: dict[str, float] = field(default_factory=dict)
    slave_stderr: list[str] = field(default_factory=list)
    library: GestureLibrary | None = None


def read_log(path: Path) -> list[dict[str, Any]]:
    """The events of a JSON-lines log.

    Raises:
        HandymanError: a line is not a JSON object (names the file and line).
    """
    events = []
    with path.open(encoding="utf-8") as f:
        for n, line in enumerate(f, start=1):
            if not line.strip():
                continue
            try:
                event = json.loads(line)
            except json.JSONDecodeError as exc:
                raise HandymanError(f"{path}:{n}: not JSON ({exc.msg})") from None
            if not isinstance(event, dict) or "event" not in event:
                raise HandymanError(f"{path}:{n}: not a log event")
            events.append(event)
    return events


class _Slave:
    """The slave subprocess: start, wait for its port, forward its stderr, stop."""

    def __init__(
        self, args: list[str], progress: Progress, env: dict[str, str] | None = None
    ) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "handyman", "slave", *args],
            env=None if env is None else {**os.environ, **env},
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        self.lines: list[str] = []
        # (line, monotonic time it arrived); None at the end of the stream
        self._queue: queue.SimpleQueue[tuple[str, float] | None] = queue.SimpleQueue()
        self._progress = progress
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.proc.stderr is not None
        for line in self.proc.stderr:
            self._queue.put((line.rstrip("\n"), time.monotonic()))
        self._queue.put(None)

    def wait_listening(self, timeout: float) -> tuple[str, float]:
        """The slave's address and the monotonic time its line arrived."""
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                self.kill()
                raise HandymanError(f"the slave did not start within {timeout:g} s")
            try:
                item = self._queue.get(timeout=left)
            except queue.Empty:
                continue
            if item is None:
                self.proc.wait()
                detail = "; ".join(self.lines[-3:]) or "no output"
                raise HandymanError(
                    f"the slave exited with code {self.proc.returncode} before listening: {detail}"
                )
            line, arrived = item
            self.lines.append(line)
            if line.startswith(_LISTENING):
                return line[len(_LISTENING) :].strip(), arrived
            self._progress(f"slave: {line.removeprefix('handyman: slave: ')}")

    def stop(self, timeout: float) -> int:
        """SIGTERM, wait for the exit; returns the exit code."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        try:
            code = self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.kill()
            raise HandymanError(f"the slave did not stop within {timeout:g} s of SIGTERM") from None
        self._reader.join(timeout=2.0)
        while True:
            try:
                item = self._queue.get_nowait()
            except queue.Empty:
                break
            if item is not None:
                self.lines.append(item[0])
        return code

    def kill(self) -> None:
        """Kill the process (when something went wrong)."""
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()

    def terminate(self, timeout: float = 2.0) -> None:
        """Stop it politely if it still runs (it writes its final line), else kill it."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.kill()


def _slave_target(path: Path) -> tuple[str, Any, Any]:
    """(state name, manipulation, task) of the slave's last complete ``state`` line in its
    log (standby before its first); a line still being written is skipped."""
    last: tuple[str, Any, Any] = ("standby", None, None)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return last
    for line in text.splitlines(keepends=True):
        if not line.endswith("\n"):
            break
        try:
            event = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(event, dict) and event.get("event") == "state":
            name = slave_state_name(event["state"], event.get("mode"))
            last = (name, event.get("manipulation"), event.get("task"))
    return last


def _wait_in_step(
    slave_log: Path, final: dict[str, Any], proc: subprocess.Popen[str], timeout: float
) -> bool:
    """Wait until the slave's log shows the master's ``final`` event's state, manipulation
    and task (:func:`expected_slave`), at most ``timeout`` s or until the slave exits;
    whether it got there."""
    want = expected_slave(final["state"])
    deadline = time.monotonic() + timeout
    while True:
        state, manipulation, task = _slave_target(slave_log)
        if state in want and manipulation == final["manipulation"] and task == final["task"]:
            return True
        if proc.poll() is not None or time.monotonic() >= deadline:
            return False
        time.sleep(_CATCH_UP_POLL)


class _CapturingLoop(MasterLoop):
    """The master's per-frame path, recording every frame (:class:`TraceRecorder`) with
    its send time and latency."""

    def __init__(self, pipeline: MasterPipeline, sender: Sender) -> None:
        super().__init__(pipeline.recognize, pipeline.session, sender)
        self.pipeline = pipeline
        self.recorder = TraceRecorder()
        self.send_wall: list[float] = []

    def process(self, frame: GloveFrame) -> MasterFrame:
        """Handle one frame (as :class:`MasterLoop`) and record it."""
        t0 = time.perf_counter()
        out = super().process(frame)
        latency = time.perf_counter() - t0
        self.send_wall.append(time.monotonic())
        self.recorder.add(out, self.session, latency)
        return out


def _progress_frames(
    frames: Iterator[GloveFrame],
    kept: list[GloveFrame],
    progress: Progress,
    status: Callable[[], str],
    every: float = 5.0,
) -> Iterator[GloveFrame]:
    """Pass frames through, keeping them, with a progress line every ``every`` s of
    glove time."""
    next_report = 0.0
    for frame in frames:
        kept.append(frame)
        if frame.t >= next_report:
            progress(f"master: glove t = {frame.t:5.1f} s, {status()}")
            next_report = frame.t + every
        yield frame


def run_demo(config: DemoConfig, progress: Progress) -> DemoRun:
    """Run the demo (see the module docstring); the report is written by the caller.

    Raises:
        HandymanError: the slave does not start or stop, or a log cannot be read.
    """
    from ..core.gestures import load_library
    from ..core.master.session import LinkConfig
    from ..edges.glove import open_glove
    from ..edges.glove.recording import Recording
    from ..edges.loops.runner import JsonLog, run_master
    from ..edges.net.auth import KEY_ENV, SealedSender, Sealer, generate_key
    from ..edges.net.udp import UdpSender, parse_address
    from .calibration import load_user_library

    if config.engine not in ENGINES:
        raise ValueError(f"unknown engine {config.engine!r}")
    # A broken user library, or one that does not fit the shipped gestures the virtual
    # operator performs, fails before anything starts (the report folder included).
    lib = (
        load_library()
        if config.library is None
        else load_user_library(config.library, load_library())
    )
    out = config.out
    out.mkdir(parents=True, exist_ok=True)
    for old in out.glob("snapshots/*.png"):
        old.unlink()
    master_log, slave_log = out / "master.jsonl", out / "slave.jsonl"
    snapdir = out / "snapshots"
    timings: dict[str, float] = {}
    t_start = time.monotonic()

    slave_args = [
        "--listen",
        "udp://127.0.0.1:0",
        "--robot",
        config.robot,
        "--log",
        str(slave_log),
        "--force",  # the report folder's own files, from an earlier run
        "--idle-exit",
        f"{config.idle_exit:g}",
    ]
    if config.robot == "sim":
        snapdir.mkdir(exist_ok=True)
        slave_args += ["--snapshots", str(snapdir)]
    key: bytes | None = None
    env: dict[str, str] | None = None
    if config.auth:
        # A key for this run only, handed to the slave in its environment: never on disk.
        key = generate_key()
        env = {KEY_ENV: key.hex()}
        slave_args += ["--auth", f"env:{KEY_ENV}"]
    progress(f"starting the slave: handyman slave {' '.join(slave_args)}")
    slave = _Slave(slave_args, progress, env)
    try:
        # The recogniser's engines are built while the slave starts up.
        recognizer = make_recognizer(config.engine, lib)
        address, slave_start = slave.wait_listening(_SLAVE_START_TIMEOUT)
        timings["slave_start_s"] = slave_start - t_start
        progress(f"slave listening on {address} (robot {config.robot})")
        kept: list[GloveFrame] = []
        with open_glove(config.url, paced=False) as src:
            pipeline = MasterPipeline.for_library(
                lib, recognizer, rate=src.rate, sensors=src.sensors, guard=config.guard
            )
            log = JsonLog(str(master_log))
            try:
                with UdpSender(parse_address(address, what="slave")) as udp:
                    sender: Sender = udp if key is None else SealedSender(udp, Sealer(key))
                    capture = _CapturingLoop(pipeline, sender)

                    def status() -> str:
                        s = pipeline.status
                        return s.state.value + (
                            f" {s.manipulation.value}" if s.manipulation else ""
                        )

                    progress(
                        f"master: {config.engine} recogniser, {config.url}, speed {config.speed:g}"
                    )
                    t_master = time.monotonic()
                    summary = run_master(
                        _progress_frames(iter(src), kept, progress, status),
                        capture,
                        log=log,
                        speed=config.speed,
                        rate=src.rate,
                        tail=LinkConfig().resync_frames,
                    )
                    timings["master_s"] = time.monotonic() - t_master
            finally:
                log.close()
        progress(
            f"master: done, {summary.frames} frames, {summary.sent} datagrams, final state "
            f"{summary.status.state.value}"
        )
        # The slave may still be working through the last datagrams (a loaded machine):
        # stop it only once its log shows the master's final state, or the bound passes.
        final = read_log(master_log)[-1]
        if not _wait_in_step(slave_log, final, slave.proc, _CATCH_UP_TIMEOUT):
            progress(
                f"slave: not in step with the master's final state {final['state']} "
                f"after {_CATCH_UP_TIMEOUT:g} s; stopping it anyway"
            )
        time.sleep(_SETTLE)
        code = slave.stop(_SLAVE_STOP_TIMEOUT)
        if code != 0:
            raise HandymanError(f"the slave exited with code {code}: {'; '.join(slave.lines[-3:])}")
        for line in slave.lines[1:]:
            progress(f"slave: {line.removeprefix('handyman: slave: ')}")
    except BaseException:  # also Ctrl-C: never leave the slave behind
        slave.terminate()
        raise
    timings["live_s"] = time.monotonic() - t_start

    recording = Recording.from_frames(kept, rate=src.rate)
    trace = capture.recorder.trace(recording, lib)
    progress("offline: the same frames through both recognisers")
    offline = {
        e: trace_master(recording, make_recognizer(e, lib), lib, guard=config.guard)
        for e in ENGINES
    }
    return DemoRun(
        config=config,
        recording=recording,
        trace=trace,
        offline=offline,
        master_events=read_log(master_log),
        slave_events=read_log(slave_log),
        send_wall=np.array(capture.send_wall),
        slave_start=slave_start,
        snapshots=sorted(snapdir.glob("*.png")) if snapdir.is_dir() else [],
        timings=timings,
        slave_stderr=slave.lines,
        library=lib,
    )


# -- what the run shows ------------------------------------------------------------------

#: Master and slave states on one axis: the slave's (state, mode) named like the master's.
STATE_ORDER: tuple[str, ...] = (
    *MASTER_STATES[:3],  # standby and the formations
    "release",  # the slave's own state, between the formations and the grasps
    *MASTER_STATES[3:],
)


def slave_state_name(state: str, mode: str | None) -> str:
    """The slave's (state, mode) as a name on :data:`STATE_ORDER` (``grasp`` in mode 3 →
    ``grasp3``; the slave's release and standby have no mode)."""
    if state in ("standby", "release") or mode is None:
        return state
    return f"{state}_pistol" if mode == "pistol" else f"{state}{mode}"


def expected_slave(master_state: str) -> set[str]:
    """Slave state names in step with a master state (``docs/state-machines.md``, "How
    they meet"): a formation is standby, or release right after holding something."""
    if master_state.startswith("formation"):
        return {"standby", "release"}
    return {master_state}


def slave_per_frame(run: DemoRun) -> list[str]:
    """The slave's state name on each of the master's frames, from its ``state`` events put
    on the master's send times by wall clock."""
    n = len(run.trace)
    events = [e for e in run.slave_events if e["event"] == "state"]
    wall = np.array([run.slave_start + e["t"] for e in events])  # (events,)
    idx = np.searchsorted(wall, run.send_wall[:n], side="right") - 1  # (n,) last event before
    return [
        slave_state_name(events[i]["state"], events[i]["mode"]) if i >= 0 else "standby"
        for i in idx.tolist()
    ]


def _lags(run: DemoRun) -> dict[str, Any]:
    """Wall-clock time from each master change into a grasp, manipulation or standby state
    (its first state word leaving the socket) until the slave's ``state`` event shows it
    in step; changes the master left before the slave followed are counted apart."""
    tr = run.trace
    events = [e for e in run.slave_events if e["event"] == "state"]
    wall = np.array([run.slave_start + e["t"] for e in events])  # (events,)
    lags: list[float] = []
    missed = 0
    for i in range(1, len(tr)):
        now = (tr.states[i], tr.manipulation[i])
        if now == (tr.states[i - 1], tr.manipulation[i - 1]) or tr.states[i].startswith(
            "formation"
        ):
            continue
        until = next(
            (j for j in range(i + 1, len(tr)) if (tr.states[j], tr.manipulation[j]) != now),
            len(tr),
        )
        end = run.send_wall[until] if until < len(tr) else np.inf
        hit = [
            k
            for k in np.flatnonzero((wall >= run.send_wall[i]) & (wall <= end)).tolist()
            if slave_state_name(events[k]["state"], events[k]["mode"]) == tr.states[i]
            and events[k]["manipulation"] == tr.manipulation[i]
        ]
        if hit:
            lags.append(float(wall[hit[0]] - run.send_wall[i]))
        else:
            missed += 1
    ms = np.array(lags) * 1e3
    return {
        "changes": len(lags),
        "not_followed": missed,
        "p50_ms": float(np.percentile(ms, 50)) if len(ms) else None,
        "max_ms": float(ms.max()) if len(ms) else None,
    }


def demo_results(run: DemoRun) -> dict[str, Any]:
    """Every number of the demo report, JSON-ready (without provenance)."""
    from ..core.gestures import load_library
    from . import evaluation as ev
    from .experiments import SIX_DOF, manipulation_metrics, session_counted

    library = run.library if run.library is not None else load_library()
    tr, rec = run.trace, run.recording
    seconds = len(rec) / rec.rate
    master_final = run.master_events[-1]
    slave_final = run.slave_events[-1]
    sent = int(master_final["stats"]["sent"])
    received = int(slave_final["stats"]["received"])
    stats = [e for e in run.slave_events if e["event"] == "stats"]
    expected = expected_slave(master_final["state"])
    live_engine = run.config.engine
    offline_live = run.offline[live_engine]
    matches = bool(
        offline_live.gestures == tr.gestures
        and offline_live.states == tr.states
        and np.array_equal(offline_live.bytes, tr.bytes)
    )
    manipulations: dict[str, dict[str, Any]] = {}
    present = [m for m in (*SIX_DOF, "PG") if np.any(tr.labels == m)]
    not_entered = []
    for m in present:
        on = np.flatnonzero(tr.labels == m)
        if not any(tr.manipulation[i] == m for i in on):
            states = sorted({tr.states[i] for i in on})
            not_entered.append({"manipulation": m, "frames": len(on), "master_states": states})
        manipulations[m] = {}
        for engine, trace in run.offline.items():
            x = manipulation_metrics(trace, m, library)
            manipulations[m][engine] = {
                "frames": x["active_frames"],
                "unintended_travel": float(sum(x["drift_performing"]["total"].values())),
                "unintended_recognition": x["unintended_recognition"],
                "jitter": x["jitter"]["per_second"],
                "dropouts": x["flicker"]["per_second"],
                "recognised": x["flicker"]["recognised"],
                "rom_mean": x["range"]["mean"],
                "rom_peak": x["range"]["peak"],
                "strokes": x["range"]["strokes"],
            }
    recognition = {
        e: ev.confusion(
            t.labels.tolist(), t.gestures, library.names, counted=session_counted(t, library)
        ).as_dict()
        for e, t in run.offline.items()
    }
    changes = [
        {
            "t": float(tr.t[i]),
            "master": tr.states[i] + (f" {tr.manipulation[i]}" if tr.manipulation[i] else ""),
        }
        for i in range(len(tr))
        if i == 0
        or (tr.states[i], tr.manipulation[i]) != (tr.states[i - 1], tr.manipulation[i - 1])
    ]
    return {
        "config": run.config.as_dict(),
        "timings": dict(run.timings),
        "glove": {"frames": len(rec), "seconds": seconds, "rate": rec.rate},
        "master": master_final,
        "guard": {
            **run.config.guard.as_dict(),
            "glove_mismatch": bool(master_final["stats"].get("glove_mismatch", False)),
            "stuck_timeouts": int(master_final["stats"].get("stuck_timeouts", 0)),
            "deferred": int(master_final["stats"].get("deferred", 0)),
            "events": [e for e in run.master_events if e["event"] in {g.value for g in GuardEvent}],
        },
        "slave": slave_final,
        "consistency": {
            "master_final": master_final["state"],
            "slave_final": slave_state_name(slave_final["state"], slave_final["mode"]),
            "state_in_step": slave_state_name(slave_final["state"], slave_final["mode"])
            in expected,
            "manipulation_matches": slave_final["manipulation"] == master_final["manipulation"],
            "task_matches": slave_final["task"] == master_final["task"],
            "offline_matches_live": matches,
        },
        "link": {
            "sent": sent,
            "received": received,
            "lost": sent - received,
            "invalid": int(slave_final["stats"]["invalid"]),
            "unknown_peer": int(slave_final["stats"]["unknown_peer"]),
            "gaps": int(stats[-1]["gaps"]) if stats else 0,
            "link_losses": int(stats[-1]["link_losses"]) if stats else 0,
            "ignored": int(stats[-1]["ignored"]) if stats else 0,
            "bandwidth": ev.bandwidth(
                len(rec), seconds, payload_bytes=DATAGRAM_SIZE if run.config.auth else 1
            ).as_dict(),
            "auth": slave_final["stats"].get("auth"),
            "lag": _lags(run),
        },
        "latency": ev.latency(tr.latency if tr.latency is not None else []).as_dict(),
        "manipulations": manipulations,
        "not_entered": not_entered,
        "recognition": recognition,
        "changes": changes,
        "snapshots": _snapshots(run),
        "missed": missed_frames(run.offline["fuzzy"], library),
    }


#: Missed spans the demo report explains (the longest; results.json counts them all).
MISSED_SHOWN = 12
#: Missed frames of one expected gesture closer than this (s) belong to one span.
MISSED_GAP_S = 0.2


def missed_frames(
    trace: Trace, library: GestureLibrary, *, shown: int = MISSED_SHOWN
) -> dict[str, Any]:
    """Frames where a gesture was expected but not recognised, explained by the coach.

    A frame is expected to be its label's gesture when it counts for recognition
    (:func:`handyman.apps.experiments.session_counted`). Missed frames with one label and
    less than :data:`MISSED_GAP_S` apart form a span; the ``shown`` spans with the most
    missed frames (in time order) each get the coach's advice
    (:meth:`handyman.apps.coach.Coach.advise`) for their middle missed frame, in the master
    state the recogniser saw (the state before the frame).

    Returns:
        ``counted`` and ``missed`` frames, ``spans`` (how many), ``by_gesture`` (missed
        frames per expected gesture) and ``shown``: one entry per explained span.
    """
    from .coach import Coach
    from .experiments import session_counted

    counted = session_counted(trace, library)  # (n,)
    got = np.array([g or "" for g in trace.gestures])
    missed = counted & (got != trace.labels)  # (n,)
    gap = max(1, round(MISSED_GAP_S * trace.rate))
    spans: list[list[int]] = []  # the missed frames of each span
    for i in np.flatnonzero(missed).tolist():
        last = spans[-1][-1] if spans else -gap - 1
        if i - last <= gap and trace.labels[i] == trace.labels[last]:
            spans[-1].append(i)
        else:
            spans.append([i])
    longest = sorted(sorted(spans, key=lambda s: -len(s))[:shown])
    before = ("standby", *trace.states[:-1])  # the state each frame was recognised in
    coach = Coach(library)
    entries = []
    for frames in longest:
        a, b = frames[0], frames[-1] + 1
        k = frames[(len(frames) - 1) // 2]
        expected = str(trace.labels[k])
        advice = coach.advise(expected, trace.features[k], before[k])
        seen = [trace.gestures[i] or "none" for i in frames]
        recognised = max(dict.fromkeys(seen), key=seen.count)
        entries.append(
            {
                "expected": expected,
                "start_t": float(trace.t[a]),
                "end_t": float(trace.t[b - 1]),
                "frames": len(frames),
                "recognised": recognised,
                "frame_t": float(trace.t[k]),
                "state": before[k],
                "strength": advice.strength,
                "posture": advice.posture,
                "worst": advice.worst or "none",
                "firing": ", ".join(f"{n} {v:.2f}" for n, v in advice.firing.items()) or "none",
                "hint": "; ".join(advice.hints()) or "every input is inside its range",
                "advice": advice.as_dict(),
            }
        )
    labels = trace.labels[missed]
    return {
        "engine": "fuzzy",
        "counted": int(counted.sum()),
        "missed": int(missed.sum()),
        "spans": len(spans),
        "by_gesture": {g: int(np.sum(labels == g)) for g in library.names if np.any(labels == g)},
        "shown": entries,
    }


def snapshot_label(name: str, *, final: bool = False) -> tuple[float | None, str]:
    """The slave time and a caption from a snapshot file name
    (``03-012.345s-manipulation-3-xt.png`` → ``(12.345, "end of manipulation 3 XT")``;
    the slave writes its last one when it stops, ``final`` then)."""
    parts = name.removesuffix(".png").split("-")
    t: float | None = None
    if len(parts) >= 3 and parts[1].endswith("s"):
        try:
            t = float(parts[1][:-1])
        except ValueError:
            t = None
    if t is None:
        return None, name
    words = [w.upper() if w in ("xr", "xt", "yr", "yt", "zr", "zt", "pg") else w for w in parts[2:]]
    return t, f"{'final' if final else 'end of'} {' '.join(words)}"


def _snapshots(run: DemoRun) -> list[dict[str, Any]]:
    """Each snapshot with its caption and the glove time of the frame sent last before it.

    The slave writes a snapshot just before its status changes, so snapshot k belongs to
    the slave's state event k + 1 (whose time is on the wall clock), and the last one to
    its stop; the simulation's own clock, in the file name, may have skipped ahead less
    than the wall clock when the slave fell behind, so it is used only when the counts do
    not match.
    """
    events = [e for e in run.slave_events if e["event"] == "state"]
    paired = len(events) == len(run.snapshots)
    out = []
    for i, p in enumerate(run.snapshots):
        last = i == len(run.snapshots) - 1
        t, label = snapshot_label(p.name, final=last)
        if paired:
            wall = run.send_wall[-1] if last else run.slave_start + events[i + 1]["t"]
        else:
            wall = None if t is None else run.slave_start + t
        glove_t = None
        if wall is not None:
            k = int(np.searchsorted(run.send_wall, wall, side="right")) - 1
            glove_t = float(run.trace.t[min(max(k, 0), len(run.trace) - 1)])
        out.append(
            {"file": f"snapshots/{p.name}", "slave_t": t, "glove_t": glove_t, "label": label}
        )
    return out
