"""Running the demo: the slave process, the master's live run through the real master path,
and the offline runs of the same frames (:func:`run_demo`).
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

from ...core.master.guard import GuardConfig
from ...core.master.pipeline import MasterPipeline
from ...core.recognizers import ENGINES, make_recognizer
from ...edges.loops.runner import MasterLoop
from ...edges.mujoco.pose_log import LATENCY_RATE
from ...errors import HandymanError
from ..experiments import Trace, TraceRecorder, trace_master
from .analysis import expected_slave, slave_state_name
from .animation import (
    ANIMATION_FPS,
    INPUT_NAME,
    AnimationProcess,
    animation_plan,
    pose_glove_times,
)
from .recording import master_recording, merge_recording, session_summary, slave_record_args

if TYPE_CHECKING:
    from ...core.frame import GloveFrame
    from ...core.gestures import GestureLibrary
    from ...core.link.transport import Sender
    from ...core.master.session import MasterFrame
    from ...edges.glove.recording import Recording
    from ...sim.operator import Truth


#: Default replay speed: the 49 s session in about 25 s, well inside a minute on 2 cores.
DEFAULT_SPEED = 2.0
_LISTENING = "handyman: slave: listening on "
_SLAVE_START_TIMEOUT = 30.0  # s; MuJoCo's first import can take a few seconds
_SLAVE_STOP_TIMEOUT = 20.0  # s for the final snapshot and log line after SIGTERM
_SETTLE = 0.5  # s of wall time the hand gets to finish its last motion before SIGTERM
_CATCH_UP_TIMEOUT = 15.0  # s the slave gets to reach the master's final state (a busy machine)
_CATCH_UP_POLL = 0.05  # s between reads of the slave's log while waiting for that
_ANIMATION_TIMEOUT = 120.0  # s the animation may still need once the report is drawn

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
        hand: the slave's ``--hand`` (a shipped hand's name or a hand folder), None for
            the default hand.
        idle_exit: the slave's ``--idle-exit``: a safety net should this process die.
        fit: the simulated glove's misfit factor (``sim://...&fit=``; 1 = as built in).
        library: a user gesture library for the master's recogniser (``handyman
            calibrate``), None for the shipped one. The virtual operator performs the
            shipped gestures either way.
        auth: run the link in authenticated mode (a fresh key for this run only).
        guard: the master's guard (live and offline runs alike).
        record: the session file to write (``--record``), or None.
    """

    out: Path = Path("handyman-demo")
    scenario: str = "session"
    engine: str = "fuzzy"
    subject: int = 0
    seed: int = 0
    mode: int = 3
    speed: float = DEFAULT_SPEED
    robot: str = "sim"
    hand: str | None = None
    idle_exit: float = 30.0
    fit: float = 1.0
    library: str | None = None
    auth: bool = False
    guard: GuardConfig = field(default_factory=GuardConfig)
    record: Path | None = None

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
            "hand": self.hand,
            "url": self.url,
            "fit": self.fit,
            "library": self.library,
            "auth": self.auth,
            "guard": self.guard.as_dict(),
            "record": None if self.record is None else str(self.record),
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
        pose_events: the slave's object-pose log (``--pose-log``), empty without the hand.
        truth: what the virtual operator intended on each frame (its strokes), None if the
            frames cannot be simulated again (a scenario that is not the source's).
        animation: the process rendering the animation (robot ``sim``), None without.
        animation_error: why there is no animation, when it could not be started.
        session: ``handyman session info``'s summary of the recorded session file
            (``--record``), None without one.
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
    pose_events: list[dict[str, Any]] = field(default_factory=list)
    truth: Truth | None = None
    animation: AnimationProcess | None = None
    animation_error: str | None = None
    session: dict[str, Any] | None = None

    def finish_animation(self, timeout: float = _ANIMATION_TIMEOUT) -> dict[str, Any] | None:
        """Wait for the animation; ``animation.json``'s content, ``{"error": why}`` when it
        failed, None when there is none."""
        if self.animation is None:
            return None if self.animation_error is None else {"error": self.animation_error}
        try:
            return self.animation.finish(timeout)
        except HandymanError as exc:
            return {"error": str(exc)}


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


def run_demo(config: DemoConfig, progress: Progress, *, backend: str = "auto") -> DemoRun:
    """Run the demo (see the module docstring); the report is written by the caller.

    ``backend`` is the fuzzy engines' path (the same numbers either way).

    Raises:
        HandymanError: the slave does not start or stop, or a log cannot be read.
    """
    from ...core.master.session import LinkConfig
    from ...edges.glove import open_glove
    from ...edges.glove.recording import Recording
    from ...edges.library import load_library
    from ...edges.loops.priority import heap_frozen
    from ...edges.loops.runner import JsonLog, run_master
    from ...edges.net.auth import KEY_ENV, SealedSender, Sealer, generate_key, sequence_now
    from ...edges.net.udp import UdpSender, parse_address
    from ..calibration import load_user_library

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
    pose_log = out / "pose.jsonl"
    poses_file = out / "slave-poses.npz"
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
        "--status-every",
        "0",  # the demo prints its own progress; the slave's lines stay its notices
    ]
    slave_args += slave_record_args(config)
    if config.robot == "sim":
        snapdir.mkdir(exist_ok=True)
        # Poses at the animation's rate in glove time, which runs speed × the slave's clock.
        rate = ANIMATION_FPS * config.speed
        slave_args += ["--snapshots", str(snapdir), "--poses", str(poses_file)]
        slave_args += ["--poses-rate", f"{rate:g}"]
        slave_args += ["--pose-log", str(pose_log), "--pose-rate", f"{LATENCY_RATE:g}"]
        if config.hand is not None:
            slave_args += ["--hand", config.hand]
    elif pose_log.exists():
        pose_log.unlink()  # an earlier run's, not this one's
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
        recognizer = make_recognizer(config.engine, lib, backend=backend)
        timings["recognizer_s"] = time.monotonic() - t_start
        address, slave_start = slave.wait_listening(_SLAVE_START_TIMEOUT)
        timings["slave_start_s"] = slave_start - t_start
        timings["ready_s"] = time.monotonic() - t_start
        progress(
            f"slave listening on {address} (robot {config.robot}) after "
            f"{timings['slave_start_s']:.1f} s; the master's recogniser was built in "
            f"{timings['recognizer_s']:.1f} s meanwhile"
        )
        kept: list[GloveFrame] = []
        with open_glove(config.url, paced=False) as src:
            pipeline = MasterPipeline.for_library(
                lib, recognizer, rate=src.rate, sensors=src.sensors, guard=config.guard
            )
            log = JsonLog(str(master_log))
            rec = master_recording(config, lib, rate=src.rate, sensors=src.sensors)
            try:
                with UdpSender(parse_address(address, what="slave")) as udp:
                    wire: Sender = udp if rec is None else rec.tap(udp)
                    sealer = None if key is None else Sealer(key, sequence_now())
                    sender: Sender = wire if sealer is None else SealedSender(wire, sealer)
                    capture = _CapturingLoop(pipeline, sender)
                    loop: MasterLoop = capture if rec is None else rec.wrap(capture)

                    def status() -> str:
                        s = pipeline.status
                        return s.state.value + (
                            f" {s.manipulation.value}" if s.manipulation else ""
                        )

                    progress(
                        f"master: {config.engine} recogniser, {config.url}, speed {config.speed:g}"
                    )
                    t_master = time.monotonic()
                    with heap_frozen():  # the recogniser's engines stay out of full GC passes
                        summary = run_master(
                            _progress_frames(iter(src), kept, progress, status),
                            loop,
                            log=log,
                            speed=config.speed,
                            rate=src.rate,
                            tail=LinkConfig().resync_frames,
                        )
                    timings["master_s"] = time.monotonic() - t_master
            finally:
                log.close()
                if rec is not None:
                    rec.close()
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
    merged = merge_recording(config)
    session = None
    if merged is not None:
        progress(
            f"session recorded: {config.record} "
            f"(slave clock: {merged['clocks']['slave']['method']})"
        )
        session = session_summary(config)

    recording = Recording.from_frames(kept, rate=src.rate)
    truth = _truth(config, recording)
    pose_events = read_log(pose_log) if config.robot == "sim" else []
    if pose_events and pose_events[0].get("start") is not None:
        # The slave's own start on the shared monotonic clock: the arrival of its
        # "listening" line is late by however long this process held the GIL then (the
        # recogniser's engines are built meanwhile; seconds on a busy machine).
        slave_start = float(pose_events[0]["start"])
    trace = capture.recorder.trace(recording, lib)
    send_wall = np.array(capture.send_wall)
    animation, animation_error = None, None
    if config.robot == "sim":
        try:
            animation = _start_animation(out, poses_file, trace, send_wall, slave_start)
            progress("animation: rendering the slave's poses in the background")
        except HandymanError as exc:
            animation_error = str(exc)
            progress(f"animation: none ({exc})")
    progress("offline: the same frames through both recognisers")
    offline = {
        e: trace_master(
            recording, make_recognizer(e, lib, backend=backend), lib, guard=config.guard
        )
        for e in ENGINES
    }
    return DemoRun(
        config=config,
        recording=recording,
        trace=trace,
        offline=offline,
        master_events=read_log(master_log),
        slave_events=read_log(slave_log),
        send_wall=send_wall,
        slave_start=slave_start,
        snapshots=sorted(snapdir.glob("*.png")) if snapdir.is_dir() else [],
        timings=timings,
        slave_stderr=slave.lines,
        library=lib,
        pose_events=pose_events,
        truth=truth,
        animation=animation,
        animation_error=animation_error,
        session=session,
    )


def _truth(config: DemoConfig, recording: Recording) -> Truth | None:
    """The virtual operator's truth for the demo's frames: the same simulation once more
    (a few tens of ms); None if its frames are not the ones the master read."""
    from ...sim.operator import simulate_with_truth
    from ...sim.scenarios import resolve_scenario

    again, truth = simulate_with_truth(
        resolve_scenario(config.scenario),
        subject=config.subject,
        seed=config.seed,
        mode=config.mode,
        fit=config.fit,
    )
    if again.raw.shape != recording.raw.shape or not np.array_equal(again.raw, recording.raw):
        return None
    return truth


def _start_animation(
    out: Path, poses_file: Path, trace: Trace, send_wall: np.ndarray, slave_start: float
) -> AnimationProcess:
    """Put the slave's poses on the glove's clock, write the animation's input and start
    rendering it (:mod:`.animation`)."""
    from ...edges.mujoco.poses import load_poses
    from .animation import write_input

    for name in ("animation.json", "animation.mp4", "animation-strip.png"):
        (out / name).unlink(missing_ok=True)
    poses = load_poses(poses_file)
    glove = pose_glove_times(poses.t, slave_start, send_wall[: len(trace)], trace.t)
    frames, index = animation_plan(trace, glove, ANIMATION_FPS)
    write_input(out / INPUT_NAME, frames, poses.qpos[index])
    return AnimationProcess(out, ANIMATION_FPS)
