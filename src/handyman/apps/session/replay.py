"""``handyman session replay``: the recorded glove stream through the current recogniser,
or the recorded commands, optionally onto the simulated hand.

Re-recognising (the default) runs every recorded glove frame through
:class:`~handyman.core.master.pipeline.MasterPipeline` (the master's one per-frame path),
built from the library stored in the file (or ``library``), the recorded engine and
guard, and compares each frame's recognised gesture and sent byte with the recorded ones.
``commands``: the recorded bytes are replayed as they were sent, nothing re-recognised.
Either stream then drives the slave's state machine, and, with a hand, the simulated hand.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from ...core.frame import GloveFrame
from ...core.gestures.tomlfile import loads_library
from ...core.master.guard import Clutch, GuardConfig
from ...core.master.pipeline import MasterPipeline
from ...core.recognizers import make_recognizer
from ...core.slave import SlaveConfig, SlaveMachine
from ...errors import HandymanError

if TYPE_CHECKING:
    from ...core.gestures import GestureLibrary
    from ...edges.session import Session

__all__ = ["Difference", "ReplayResult", "recorded_library", "replay_session"]

_PEER = ("127.0.0.1", 50090)


@dataclass(frozen=True)
class Difference:
    """A frame where the replay differs from the recording."""

    frame: int
    t: float
    what: str  # "gesture" or "byte"
    recorded: Any
    replayed: Any


@dataclass
class ReplayResult:
    """What a replay did.

    Attributes:
        mode: ``"recognise"`` or ``"commands"``.
        frames: frames replayed (tail included).
        differences: per-frame differences (re-recognising only).
        gesture_differences, byte_differences: their counts.
        slave_states: the slave's task states in order (name, first frame).
        final: the slave's final target (state, manipulation, task).
        hand: the simulated hand driven, or None.
        hand_final: the hand's final joint targets and object pose (with a hand).
    """

    mode: str
    frames: int = 0
    differences: list[Difference] = field(default_factory=list)
    gesture_differences: int = 0
    byte_differences: int = 0
    slave_states: list[tuple[str, int]] = field(default_factory=list)
    final: dict[str, Any] = field(default_factory=dict)
    hand: str | None = None
    hand_final: dict[str, Any] = field(default_factory=dict)


def recorded_library(session: Session) -> GestureLibrary:
    """The gesture library stored in the file (its hash checked).

    Raises:
        HandymanError: missing, or its hash differs from the recorded one.
    """
    blob = session.attachments.get("library.toml")
    master = session.info.get("master")
    if blob is None or master is None:
        raise HandymanError(f"{session.path}: no gesture library in the file (no master side)")
    if hashlib.sha256(blob).hexdigest() != master.get("library_sha256"):
        raise HandymanError(f"{session.path}: library.toml does not match its recorded hash")
    return loads_library(blob.decode("utf-8"), source=f"{session.path}:library.toml")


def _guard(master: dict[str, Any]) -> GuardConfig:
    g = master.get("guard")
    if g is None:
        return GuardConfig()
    return GuardConfig(**{**g, "clutch": Clutch(g["clutch"])})


def _frames(session: Session) -> list[GloveFrame]:
    return [
        GloveFrame(m.data["t"], m.data["values"], m.data["status"], m.data["button"])
        for m in session.messages("/glove/raw")
    ]


def replay_session(
    session: Session,
    *,
    commands: bool = False,
    library: GestureLibrary | None = None,
    engine: str | None = None,
    hand: str | None = None,
    limit: int = 20,
) -> ReplayResult:
    """Replay ``session`` (see the module docstring); at most ``limit`` differences are
    kept (all are counted).

    Raises:
        HandymanError: no master side, an unknown hand or a bad hand file (a shipped hand's
            name or a hand folder, :func:`handyman.edges.hands.load_hand`), or the library
            does not fit.
    """
    master = session.info.get("master")
    if master is None:
        raise HandymanError(f"{session.path}: no master side to replay")
    if hand is not None:
        from ...edges.hands import load_hand

        load_hand(hand)  # an unknown hand or a bad hand file: one line, before any work
    rate = float(master["rate"])
    sent = session.messages("/link/sent")
    states = session.messages("/master/state")
    result = ReplayResult("commands" if commands else "recognise", hand=hand)
    stream: list[tuple[float, int]] = []  # (glove time, byte)
    if commands:
        stream = [(st.data["t"], m.data["byte"]) for st, m in zip(states, sent, strict=True)]
    else:
        lib = library or recorded_library(session)
        recognizer = make_recognizer(engine or master["engine"], lib, debounce=master["debounce"])
        pipeline = MasterPipeline.for_library(
            lib, recognizer, rate=rate, sensors=int(master["sensors"]), guard=_guard(master)
        )
        frames = _frames(session)
        recognised = {
            m.data["frame"]: m.data["gesture"] for m in session.messages("/master/recognition")
        }
        last_raw = None
        for st, m in zip(states, sent, strict=True):
            n = st.data["frame"]
            if st.data["tail"]:
                if last_raw is None:
                    raise HandymanError(f"{session.path}: a tail frame before any glove frame")
                out = pipeline.hold(last_raw)
            else:
                frame = frames[n] if n < len(frames) else None
                if frame is None:
                    raise HandymanError(f"{session.path}: frame {n} has no glove record")
                out = pipeline.process(frame)
                last_raw = frame.values
                if out.gesture != recognised.get(n):
                    result.gesture_differences += 1
                    if len(result.differences) < limit:
                        result.differences.append(
                            Difference(n, st.data["t"], "gesture", recognised.get(n), out.gesture)
                        )
            if out.byte != m.data["byte"]:
                result.byte_differences += 1
                if len(result.differences) < limit:
                    result.differences.append(
                        Difference(n, st.data["t"], "byte", m.data["byte"], out.byte)
                    )
            stream.append((st.data["t"], out.byte))
    result.frames = len(stream)
    _drive(stream, rate, result)
    return result


def _drive(stream: list[tuple[float, int]], rate: float, result: ReplayResult) -> None:
    """The byte stream through the slave machine (and the hand) on the glove's times."""
    machine = SlaveMachine(SlaveConfig(), start=0.0)
    robot = None
    if result.hand is not None:
        from ...edges.hands import load_hand
        from ...edges.mujoco.sim import SimRobot

        robot = SimRobot(hand=load_hand(result.hand), present=True)
    try:
        last = None
        for i, (t, byte) in enumerate(stream):
            target = machine.receive(bytes((byte,)), _PEER, t)
            if target.status != last:
                name = target.state.value + (
                    f" {target.manipulation.value}" if target.manipulation else ""
                )
                result.slave_states.append((name, i))
                last = target.status
            if robot is not None:
                robot.update(target, t)
        target = machine.target
        result.final = {
            "state": target.state.value,
            "manipulation": None if target.manipulation is None else target.manipulation.value,
            "task": target.task.as_dict(),
        }
        if robot is not None:
            robot.run_until(robot.time + 0.5)  # the last motion settles
            cmd = robot.command
            result.hand_final = {
                "joint_targets": [] if cmd is None else [round(float(v), 4) for v in cmd.q.ravel()],
                "object": None if cmd is None else cmd.object,
            }
    finally:
        if robot is not None:
            robot.close()
