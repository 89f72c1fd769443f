"""The robot-side (slave) TaskMan state machine: link words → task-space targets.

Dissimilar to the master by design (thesis 2.1): the slave has no formation state, only
``standby``, ``grasp`` (in a mode), ``manipulation`` (with a type) and ``release``. It is
driven only by what arrives over the link and outputs a :class:`TaskTarget` for the hand
controller. Pure: datagrams and times in, targets out; the socket loop lives in
:mod:`handyman.edges.loops.runner`.

Each state word from the master is classified against the slave's own state (standby,
formation, grasp, manipulation, or ``other_mode``: a grasp or manipulation in a different
mode while something is held) and moved along :data:`TRANSITIONS`. The table encodes what
a robot may do safely: an object is let go (``release``) before a grasp in another mode;
a manipulation word that finds nothing held first grasps; a grasp word during a
manipulation means the master released and grasped again, so the slave releases too.

Holding still when in doubt:

* A state word acts only when it equals the state word received before it (the master
  sends every change twice, then repeats the state at least every ``K`` frames), so one
  stale, reordered or corrupted word never moves the robot.
* The slave commands a DoF only to a value it has received *confirmed*, never to one in
  between or beyond (``docs/protocol.md``, "The no-overshoot invariant"). A run is a
  stretch of adjacent, identical datagrams. A value of the active DoF acts once its run
  is three long (the master sends each new value at least three times in a row, and the
  value it rests on on all six value slots of its cycle): one corrupted datagram, even
  duplicated by the network, is at most two. A value of a held DoF acts when its run of
  at least two (the master's refresh pair) sits where the master's schedule puts a
  refresh: after a value of the active DoF and before the current state word, or, right
  after a change of type, after the change's two state words and before a value of the
  new active DoF (then only for the previous type's DoF). It therefore acts one datagram
  late, when the run has ended. Where the slave knows the DoF (it followed it from a
  grasp it saw), a steady refresh must also carry a value heard for the DoF while it was
  active, or be repeated by the next refresh.
* Values count only in ``manipulation`` and only for the DoFs of the slave's mode.
* Watchdog: with no valid byte for ``watchdog`` seconds the slave reports the link lost
  and holds its pose (:attr:`TaskTarget.holding`); when bytes return it resumes at the
  first confirmed state word.
* Datagrams from anyone but the paired master, and datagrams that are not exactly one
  byte or carry an undefined byte, are counted and dropped.

Pairing rule: with ``peer`` configured, only that address (host, and port unless it is 0)
is accepted. Without it the slave pairs with the sender of the first one-byte datagram that
is a valid state word, and re-pairs the same way only while the link is lost, so a
restarted master is picked up and a stray sender cannot take over a live link.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from .link.codec import InvalidWord, StateWord, ValueWord, decode
from .link.transport import Address
from .vocabulary import MODE_DOFS, Dof, Mode, SlaveState, TaskPosition

__all__ = [
    "TRANSITIONS",
    "Address",
    "SlaveConfig",
    "SlaveMachine",
    "SlaveState",
    "SlaveStats",
    "SlaveStatus",
    "TaskTarget",
]


T = SlaveState

# (slave state, classified state word) → next slave state. Word classes: the master
# state's kind (standby, formation, grasp, manipulation), or other_mode for a grasp or
# manipulation word in another mode than the held object's. Standby and release hold
# nothing, so other_mode never arises there.
TRANSITIONS: Mapping[tuple[SlaveState, str], SlaveState] = MappingProxyType(
    {
        (T.STANDBY, "standby"): T.STANDBY,
        (T.STANDBY, "formation"): T.STANDBY,
        (T.STANDBY, "grasp"): T.GRASP,
        (T.STANDBY, "manipulation"): T.GRASP,
        (T.GRASP, "standby"): T.RELEASE,
        (T.GRASP, "formation"): T.RELEASE,
        (T.GRASP, "grasp"): T.GRASP,
        (T.GRASP, "manipulation"): T.MANIPULATION,
        (T.GRASP, "other_mode"): T.RELEASE,
        (T.MANIPULATION, "standby"): T.RELEASE,
        (T.MANIPULATION, "formation"): T.RELEASE,
        (T.MANIPULATION, "grasp"): T.RELEASE,
        (T.MANIPULATION, "manipulation"): T.MANIPULATION,
        (T.MANIPULATION, "other_mode"): T.RELEASE,
        (T.RELEASE, "standby"): T.STANDBY,
        (T.RELEASE, "formation"): T.RELEASE,
        (T.RELEASE, "grasp"): T.GRASP,
        (T.RELEASE, "manipulation"): T.GRASP,
    }
)

_HOLDING = (SlaveState.GRASP, SlaveState.MANIPULATION)


@dataclass(frozen=True)
class SlaveStatus:
    """The slave's task state.

    Attributes:
        state: the task state.
        mode: the mode of the grasp (grasp, manipulation) or of the object just let go
            (release); None in standby.
        manipulation: the manipulation type, set exactly in ``manipulation``.
    """

    state: SlaveState = SlaveState.STANDBY
    mode: Mode | None = None
    manipulation: Dof | None = None


@dataclass(frozen=True)
class TaskTarget:
    """What the hand controller should do now.

    Attributes:
        state, mode, manipulation: as in :class:`SlaveStatus`.
        grasped: an object is (to be) held: in ``grasp`` and ``manipulation``.
        task: the object's displacement from its grasp pose (deg, mm); zero unless
            manipulating. ``task.PG`` is the trigger travel in pistol-grip mode.
        holding: keep the current pose and ignore the other fields: the slave is not (or
            no longer) in step with the master (start-up, link lost).
        link_lost: the watchdog expired: no valid byte for ``watchdog`` seconds.
    """

    state: SlaveState
    mode: Mode | None
    manipulation: Dof | None
    grasped: bool
    task: TaskPosition
    holding: bool
    link_lost: bool

    @property
    def status(self) -> SlaveStatus:
        """The task-state part of the target."""
        return SlaveStatus(self.state, self.mode, self.manipulation)


@dataclass(frozen=True)
class SlaveConfig:
    """Link-side settings of the slave.

    Attributes:
        watchdog: seconds without a valid byte after which the link counts as lost and
            the robot holds its pose (default 0.1 s = 9 frames at 90 Hz).
        gap: seconds between two valid bytes above which the pause counts as a gap in
            :attr:`SlaveStats.gaps` (default 1.5 frame periods at 90 Hz).
        peer: the master's address ``(host, port)``; port 0 accepts any port of the host;
            None pairs with the first valid sender (see the module docstring).
    """

    watchdog: float = 0.1
    gap: float = 1.5 / 90.0
    peer: Address | None = None

    def __post_init__(self) -> None:
        for name in ("watchdog", "gap"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number of seconds, got {value}")


@dataclass(frozen=True)
class SlaveStats:
    """Counters since start.

    Attributes:
        received: datagrams from the paired master (valid or not).
        invalid: of those, datagrams that were not exactly one byte or held an undefined
            byte.
        unknown_peer: datagrams from any other sender (dropped).
        ignored: valid words that did not apply in the slave's state (a value outside
            manipulation, a value for a DoF the mode lacks, any value while holding).
        gaps: pauses between valid bytes longer than :attr:`SlaveConfig.gap`.
        link_losses: times the watchdog expired on an established link.
    """

    received: int = 0
    invalid: int = 0
    unknown_peer: int = 0
    ignored: int = 0
    gaps: int = 0
    link_losses: int = 0


class SlaveMachine:
    """The slave state machine; feed it datagrams and ticks with times in seconds.

    Args:
        config: watchdog, gap and peer settings.
        start: the time the slave starts (same clock as every later call).
    """

    def __init__(self, config: SlaveConfig | None = None, start: float = 0.0) -> None:
        self.config = config or SlaveConfig()
        self._status = SlaveStatus()
        self._task = TaskPosition.ZERO
        self._synced = False
        self._link_lost = True  # no link until the first valid byte
        self._peer: Address | None = self.config.peer
        self._last_valid: float | None = None
        self._last_state: StateWord | None = None
        # The current run of adjacent identical datagrams (None: an invalid one, or none
        # yet), its length, and the datagram just before it.
        self._run: StateWord | ValueWord | None = None
        self._run_length = 0
        self._before_run: StateWord | ValueWord | None = None
        self._before_length = 0  # the length of the run before the current one
        # Per DoF, in this manipulation: whether the slave knows the master's value (it
        # has followed the DoF since the grasp pose, or confirmed it since it last lost
        # track), the values it heard for it while it was active, and a refresh value it
        # did not believe the first time.
        self._known: set[Dof] = set()
        self._heard: dict[Dof, set[float]] = {}
        self._doubted: dict[Dof, float] = {}
        self._previous_type: Dof | None = None  # the type before the last change of type
        self._clean_grasp = False  # in grasp on a confirmed grasp word, link up since
        self._silent_since = start
        self._counts = dict.fromkeys(SlaveStats.__dataclass_fields__, 0)

    # -- outputs -------------------------------------------------------------------------

    @property
    def status(self) -> SlaveStatus:
        """The current task state."""
        return self._status

    @property
    def heard_state(self) -> StateWord | None:
        """The last state word received, acted on or still waiting for its repeat; None
        before the first and after the link is lost (a display of what the master says)."""
        return self._last_state

    @property
    def target(self) -> TaskTarget:
        """The current target for the hand controller."""
        s = self._status
        return TaskTarget(
            state=s.state,
            mode=s.mode,
            manipulation=s.manipulation,
            grasped=s.state in _HOLDING,
            task=self._task,
            holding=not self._synced,
            link_lost=self._link_lost,
        )

    @property
    def stats(self) -> SlaveStats:
        """Counters since start."""
        return SlaveStats(**self._counts)

    @property
    def peer(self) -> Address | None:
        """The master's address once paired (or as configured)."""
        return self._peer

    @property
    def last_valid(self) -> float | None:
        """Time of the last valid byte from the master, or None."""
        return self._last_valid

    # -- inputs --------------------------------------------------------------------------

    def tick(self, t: float) -> TaskTarget:
        """Advance the clock to ``t`` (runs the watchdog) and return the target."""
        since = self._last_valid if self._last_valid is not None else self._silent_since
        if not self._link_lost and t - since > self.config.watchdog:
            self._link_lost = True
            self._synced = False
            self._last_state = None
            self._break_run()
            self._known.clear()  # the master may have moved anything meanwhile
            self._clean_grasp = False
            self._counts["link_losses"] += 1
        return self.target

    def receive(self, data: bytes, source: Address, t: float) -> TaskTarget:
        """Process one datagram from ``source`` received at time ``t``."""
        self.tick(t)
        if not self._accept_from(data, source):
            self._counts["unknown_peer"] += 1
            return self.target
        self._counts["received"] += 1
        word = decode(data[0]) if len(data) == 1 else None
        if word is None or isinstance(word, InvalidWord):
            self._counts["invalid"] += 1
            self._end_run(None)  # a run is adjacent datagrams: this one breaks it
            self._break_run()
            return self.target
        if self._last_valid is not None and t - self._last_valid > self.config.gap:
            self._counts["gaps"] += 1
        self._last_valid = t
        self._link_lost = False
        if word == self._run:
            self._run_length += 1
        else:
            self._end_run(word)
            self._before_run, self._before_length = self._run, self._run_length
            self._run, self._run_length = word, 1
        if isinstance(word, StateWord):
            self._on_state(word)
        else:
            self._on_value(word)
        return self.target

    def accepts(self, source: Address) -> bool:
        """Whether a datagram from ``source`` may be looked at now.

        True for the configured peer; without one, for the paired master, and for any
        sender while unpaired or while the link is lost (it then pairs only with a valid
        state word). Any other datagram is counted :attr:`SlaveStats.unknown_peer`. The
        authenticated runner asks this before opening a datagram, so one from another
        sender cannot use up the master's sequence numbers.
        """
        configured = self.config.peer
        if configured is not None:
            host, port = configured
            return source[0] == host and (port == 0 or source[1] == port)
        return source == self._peer or self._peer is None or self._link_lost

    # -- internals -----------------------------------------------------------------------

    def _accept_from(self, data: bytes, source: Address) -> bool:
        if not self.accepts(source):
            return False
        if self.config.peer is not None or source == self._peer:
            return True
        # Unpaired, or the link was lost: a valid state word (re)pairs its sender.
        if len(data) == 1 and isinstance(decode(data[0]), StateWord):
            self._peer = source
            return True
        return False

    def _on_state(self, word: StateWord) -> None:
        if word != self._last_state:
            self._last_state = word  # pending until the same word comes again
            return
        master = word.status
        s = self._status
        kind = master.kind
        if s.state in _HOLDING and kind in ("grasp", "manipulation") and master.mode != s.mode:
            kind = "other_mode"
        new_state = TRANSITIONS[(s.state, kind)]
        if new_state is SlaveState.STANDBY:
            new = SlaveStatus()
        elif new_state is SlaveState.RELEASE:
            new = SlaveStatus(new_state, s.mode)
        elif new_state is SlaveState.GRASP:
            new = SlaveStatus(new_state, master.mode)
        else:
            new = SlaveStatus(new_state, master.mode, master.manipulation)
        if new.state is not SlaveState.MANIPULATION or s.state is not SlaveState.MANIPULATION:
            self._task = TaskPosition.ZERO  # left, or entered afresh: the grasp pose
            self._heard, self._doubted, self._previous_type = {}, {}, None
            # From a grasp it saw, the slave knows the master starts at the grasp pose
            # too; otherwise (it joined a manipulation under way) it knows nothing yet.
            fresh = new.state is SlaveState.MANIPULATION and self._clean_grasp
            self._known = set(Dof) if fresh else set()
        elif new.manipulation is not s.manipulation:
            self._previous_type = s.manipulation
        self._clean_grasp = new.state is SlaveState.GRASP and kind == "grasp"
        self._status = new
        self._synced = True

    def _break_run(self) -> None:
        self._run, self._run_length, self._before_run, self._before_length = None, 0, None, 0

    def _applies(self, word: ValueWord) -> bool:
        """Whether a value word may act now: in step, manipulating, a DoF of the mode."""
        s = self._status
        return (
            self._synced
            and s.state is SlaveState.MANIPULATION
            and s.mode is not None
            and word.dof in MODE_DOFS[s.mode]
        )

    def _is_current_state(self, word: StateWord | ValueWord | None) -> bool:
        s = self._status
        return (
            isinstance(word, StateWord)
            and word.status.kind == "manipulation"
            and word.status.mode == s.mode
            and word.status.manipulation == s.manipulation
        )

    def _is_active_value(self, word: StateWord | ValueWord | None) -> bool:
        return isinstance(word, ValueWord) and word.dof is self._status.manipulation

    def _end_run(self, after: StateWord | ValueWord | None) -> None:
        """The current run ends with ``after`` next: a held DoF's refresh acts here."""
        run = self._run
        if (
            not isinstance(run, ValueWord)
            or self._run_length < 2
            or run.dof is self._status.manipulation
            or not self._applies(run)
        ):
            return
        # Where the master's schedule puts a refresh pair: "A R R S" in the steady cycle,
        # "S S P P A" right after a change of type (P: the previous type's final value).
        # A corrupted datagram the network duplicated is a run of two too, but it lands
        # next to the genuine pair's other half, which is neither A nor S, unless that was
        # lost as well.
        before = self._before_run
        steady = self._is_active_value(before) and self._is_current_state(after)
        change = (
            self._is_current_state(before)
            and self._before_length >= 2
            and run.dof is self._previous_type
            and self._is_active_value(after)
        )
        if not (steady or change):
            return
        # A held DoF keeps the value it had when it was last active. Where the slave
        # knows the DoF, a steady refresh may set it only to a value heard for it while
        # it was active, or to a value two refreshes agree on (the slave missed the last
        # values). The pair after a change is the one place the master sends a final
        # value it may never have sent as active, so it is believed.
        dof, value = run.dof, run.value
        believed = not steady or dof not in self._known or value in self._heard.get(dof, ())
        if not believed and self._doubted.get(dof) != value:
            self._doubted[dof] = value
            return
        self._doubted.pop(dof, None)
        self._known.add(dof)
        self._heard.setdefault(dof, set()).add(value)
        self._task = self._task.with_value(dof, value)

    def _on_value(self, word: ValueWord) -> None:
        if not self._applies(word):
            self._counts["ignored"] += 1
            return
        # The active DoF goes to a value received three times in a row, and only then:
        # while the master moves faster than that, the slave waits for it (it never
        # interpolates), then goes straight to where the master stopped.
        if word.dof is self._status.manipulation:
            self._heard.setdefault(word.dof, set()).add(word.value)
            if self._run_length >= 3:
                self._task = self._task.with_value(word.dof, word.value)
                self._known.add(word.dof)
