"""The master's side of the link without I/O: gesture + glove frame → the frame's one byte.

:class:`MasterSession` is the one per-frame master pipeline after recognition: the guard
(:mod:`handyman.core.master.guard`: arming, dwell, entry, clutch, stuck states), the master state
machine, the displacement processor, a quantizer and the :class:`LinkScheduler`, which
picks the one word to send on each frame:

* On a change of state or manipulation type, the new state word on ``change_repeats``
  consecutive frames (the slave acts on a state word only when it hears it twice).
* Outside manipulation, the state word on every frame (there is nothing else to say: the
  task position is zero).
* In manipulation, a repeating cycle of ``K = state_period`` frames: one state word, then
  ``K - 3`` values of the active DoF, then a *refresh pair*: the same held DoF's value
  twice, round-robin over the mode's other DoFs. Right after a change of type, the first
  two value slots carry the previous type's final value (it just became held).
* Each new value of the active DoF goes out on ``value_repeats`` (3) adjacent frames, the
  run the slave acts on, before a newer level may replace it, and only where the newer one
  fits 3 times before the refresh pair; so while the operator moves faster than a level
  per 3 frames the slave still follows (skipping levels in between), and the value a
  stroke rests on goes out on every value slot.

With the defaults (K = 9) the slave is in step again at most ``4K + H·K`` frames after the
last lost, duplicated or reordered datagram (H: held DoFs of the mode, at most 5), that is
81 frames = 0.9 s at 90 Hz; ``docs/protocol.md`` derives the bound and
``tests/test_link_udp.py`` checks it exhaustively.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING

from ...errors import LibraryError
from ..features import Despiker
from ..link.codec import LEVELS, STEP, StateWord, ValueWord, Word, encode, quantize
from ..sensors import sensor_index
from ..vocabulary import MODE_DOFS, Dof, TaskPosition
from .displacement import DisplacementConfig, DisplacementProcessor
from .guard import Guard, GuardConfig, GuardEvent
from .machine import GESTURES, MANIPULATION_GESTURES, MasterMachine, MasterStatus, MasterStep

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..gestures import GestureLibrary

__all__ = [
    "LinkConfig",
    "LinkScheduler",
    "MasterFrame",
    "MasterSession",
    "Quantizer",
    "sensor_index_from_library",
]

# Per DoF: the DoF, its TaskPosition field name and its step. Read every frame; iterating
# the Enum and reading ``.value`` are Python-level calls.
_DOF_FIELDS: tuple[tuple[Dof, str, float], ...] = tuple((d, d.value, STEP[d]) for d in Dof)


@dataclass(frozen=True)
class LinkConfig:
    """How the master uses its one byte per frame.

    Attributes:
        state_period: K, frames; in manipulation at least one state word goes out in
            every K consecutive frames (default 9: 100 ms at 90 Hz). At least 4.
        change_repeats: frames on which a new state word is sent back to back (default 2,
            what the slave needs to act on it). At least 1.
        hysteresis: quantizer hysteresis as a fraction of a step: the sent level changes
            only when the value is more than ``0.5 + hysteresis`` steps away from it, so
            a value resting on a level boundary does not flicker (default 0.25).
        value_repeats: adjacent frames on which each new value of the active DoF goes
            out before a newer one may replace it (default 3: the run the slave needs
            to act on it). 1 sends the current level on every value slot, which the
            slave cannot confirm while the level moves faster than one per 3 frames.
    """

    state_period: int = 9
    change_repeats: int = 2
    hysteresis: float = 0.25
    value_repeats: int = 3

    def __post_init__(self) -> None:
        if self.state_period < 4:
            raise ValueError(f"state_period must be >= 4 frames, got {self.state_period}")
        if self.change_repeats < 1:
            raise ValueError(f"change_repeats must be >= 1, got {self.change_repeats}")
        if self.value_repeats < 1:
            raise ValueError(f"value_repeats must be >= 1, got {self.value_repeats}")
        if not (math.isfinite(self.hysteresis) and 0.0 <= self.hysteresis < 0.5):
            raise ValueError(f"hysteresis must be in [0, 0.5), got {self.hysteresis}")

    @property
    def resync_frames(self) -> int:
        """Frames after the last disturbance within which the slave is in step again.

        The worst of two paths (``docs/protocol.md``, "Resync bound", has the argument),
        with ``H`` the held DoFs (at most 5, 5-finger mode):

        * ``(4 + H)·K``: up to four state words (one to pair with, then release, grasp and
          manipulation in turn), then one refresh pair of each held DoF;
        * ``2·H·K + 2``: a slave that kept its state but missed every copy of a held
          DoF's last values believes a contradicting refresh only when the next round of
          the rotation agrees (two rounds), and acts on the datagram after the pair.

        With K = 9: max(81, 92) = 92 frames.
        """
        held = max(len(dofs) for dofs in MODE_DOFS.values()) - 1
        k = self.state_period
        return max((4 + held) * k, 2 * held * k + 2)


class Quantizer:
    """Task position → link levels, per DoF, with hysteresis."""

    def __init__(self, hysteresis: float = 0.25) -> None:
        self.hysteresis = hysteresis
        self._levels: dict[Dof, int] = dict.fromkeys(Dof, 0)
        self._view: Mapping[Dof, int] = MappingProxyType(self._levels)
        self._last: TaskPosition | None = None

    @property
    def levels(self) -> Mapping[Dof, int]:
        """The current level of every DoF (a read-only view)."""
        return self._view

    def reset(self) -> None:
        """All levels back to 0."""
        for dof, _, _ in _DOF_FIELDS:
            self._levels[dof] = 0
        self._last = None

    def update(self, task: TaskPosition) -> Mapping[Dof, int]:
        """Levels for ``task``; raises CodecError for values outside the link's range."""
        if task is not self._last:  # the processor returns the same object when idle
            for dof, name, step in _DOF_FIELDS:
                value = getattr(task, name)
                if abs(value / step - self._levels[dof]) > 0.5 + self.hysteresis:
                    self._levels[dof] = quantize(dof, value)
            self._last = task
        return self._view


class LinkScheduler:
    """Chooses the word to send on each frame (see the module docstring)."""

    def __init__(self, config: LinkConfig | None = None) -> None:
        self.config = config or LinkConfig()
        self._status: MasterStatus | None = None  # None: nothing sent yet
        self._current = StateWord(MasterStatus())
        self._repeats = 0  # change repeats still to send
        self._values = 0  # value words since the last state word
        self._priority: list[Dof] = []
        self._refresh = 0  # round-robin position among held DoFs
        # The active DoF's value going out since the last state word, and how many
        # adjacent frames it has gone out on (None: none yet in this stretch).
        self._run: int | None = None
        self._run_count = 0

    def next_word(self, status: MasterStatus, levels: Mapping[Dof, int]) -> Word:
        """The word for this frame, given the master's status and the DoF levels."""
        if status is not self._status and status != self._status:
            previous = self._status
            self._status = status
            self._priority = []
            if (
                previous is not None
                and previous.state is status.state
                and previous.manipulation is not None
                and previous.manipulation is not status.manipulation
            ):
                self._priority = [previous.manipulation] * 2
            self._current = StateWord(status)
            self._repeats = self.config.change_repeats
        word = self._current
        if self._repeats > 0:
            self._repeats -= 1
            self._values = 0
            self._run = None
            return word
        k = self.config.state_period
        if status.manipulation is None or status.mode is None or self._values >= k - 1:
            self._values = 0
            self._run = None
            return word
        self._values += 1
        if self._priority:
            dof = self._priority.pop()
            return ValueWord(dof, levels[dof])
        held = len(MODE_DOFS[status.mode]) > 1
        if held and self._values >= k - 2:
            others = [d for d in MODE_DOFS[status.mode] if d is not status.manipulation]
            dof = others[self._refresh % len(others)]
            if self._values == k - 1:
                self._refresh += 1
            return ValueWord(dof, levels[dof])
        return ValueWord(
            status.manipulation, self._active_value(levels[status.manipulation], k, held)
        )

    def _active_value(self, level: int, k: int, held: bool) -> int:
        """The active DoF's value for this slot: a new level replaces the one going out
        only once that one has gone out ``value_repeats`` times and the new one can too
        before the stretch of value slots ends (a refresh pair or state word would break
        its run); until then the one going out is repeated."""
        repeats = self.config.value_repeats
        left = (k - 3 if held else k - 1) - self._values + 1  # value slots left, this one too
        run = self._run
        if run is None or (level != run and self._run_count >= repeats and left >= repeats):
            self._run, self._run_count = level, 1
            return level
        self._run_count += 1
        return run


_NO_EVENTS: tuple[GuardEvent, ...] = ()


@dataclass(frozen=True)
class MasterFrame:
    """What the master did with one glove frame.

    Attributes:
        step: the state machine's step (on the gesture the guard let through).
        task: the task position as sent: quantized, in deg and mm.
        word: the word sent.
        byte: its byte.
        gesture: the gesture recognised on the frame (before the guard), or None.
        engaged: the DoF whose command followed its joint on this frame, else None.
        armed: whether the master was armed after the frame.
        events: what the guard reported on this frame.
        deferred: the guard held ``gesture`` back on this frame (arming, dwell, entry,
            clutch): recognised, but not given to the state machine.
    """

    step: MasterStep
    task: TaskPosition
    word: Word
    byte: int
    gesture: str | None = None
    engaged: Dof | None = None
    armed: bool = True
    events: tuple[GuardEvent, ...] = _NO_EVENTS
    deferred: bool = False


class MasterSession:
    """The master pipeline after recognition: one :meth:`step` per glove frame.

    Args:
        sensor_index: per DoF, the glove-frame position of the joint its displacement is
            measured on.
        displacement: gains, dead bands and saturation; the saturation must lie within
            the link's range (``docs/protocol.md``).
        link: schedule and quantizer settings.
        guard: the guard between the recognised gestures and the state machine; None
            runs the bare table on every gesture (scripted gestures, link tests). Every
            front end builds its session with :meth:`for_library`, which has it on.

    Raises:
        ValueError: a DoF's saturation exceeds what the link can carry.
    """

    def __init__(
        self,
        sensor_index: Mapping[Dof, int],
        displacement: DisplacementConfig | None = None,
        link: LinkConfig | None = None,
        guard: Guard | None = None,
    ) -> None:
        self.link = link or LinkConfig()
        self.machine = MasterMachine()
        self.processor = DisplacementProcessor(sensor_index, displacement)
        for dof in Dof:
            s = self.processor.config[dof]
            lo, hi = (level * STEP[dof] for level in LEVELS[dof])
            if s.lower < lo or s.upper > hi:
                raise ValueError(
                    f"{dof.value}: saturation [{s.lower:g}, {s.upper:g}] {dof.unit} exceeds "
                    f"the link's range [{lo:g}, {hi:g}] {dof.unit}"
                )
        self.guard = guard
        # With the guard (every front end), the displacement and the guard's joint counts
        # are despiked, as the rate estimator's are: a one-sample glove spike commands
        # nothing. Postures are matched on the raw frame.
        self._despiker = Despiker()
        self.quantizer = Quantizer(self.link.hysteresis)
        self.scheduler = LinkScheduler(self.link)
        self._sent = TaskPosition.ZERO
        self._sent_levels = dict(self.quantizer.levels)

    @classmethod
    def for_library(
        cls,
        library: GestureLibrary,
        *,
        sensors: int = 22,
        rate: float = 90.0,
        guard: GuardConfig | None = None,
        displacement: DisplacementConfig | None = None,
        link: LinkConfig | None = None,
    ) -> MasterSession:
        """The session every front end runs: displacement sensors from ``library``, and
        the guard with ``guard`` (default :class:`~handyman.core.master.guard.GuardConfig`: on).

        Raises:
            LibraryError: the library does not fit the master (see
                :func:`sensor_index_from_library`).
        """
        return cls(
            sensor_index_from_library(library, sensors),
            displacement,
            link,
            Guard(library, rate, guard or GuardConfig(), sensors),
        )

    @property
    def status(self) -> MasterStatus:
        """The master's current status."""
        return self.machine.status

    @property
    def armed(self) -> bool:
        """Whether the master takes gestures (always, without a guard)."""
        return self.guard is None or self.guard.armed

    def reset(self) -> None:
        """Back to standby with the task at zero; the guard disarms (standby must be held
        again before anything is commanded)."""
        self.machine.status = MasterStatus()
        self.processor.reset()
        self._despiker.reset()
        if self.guard is not None:
            self.guard.reset()

    def step(self, gesture: str | None, raw: ArrayLike, button: bool | None = None) -> MasterFrame:
        """Process one frame: its recognised gesture (or None), raw counts (n_sensors,) and
        the wrist button (None: unknown)."""
        guard = self.guard
        if guard is None:
            step = self.machine.step(gesture)
            engaged, since, events = step.performing, None, _NO_EVENTS
            deferred = False
        else:
            counts = self._despiker.push(raw)
            decision = guard.decide(gesture, raw, button, self.machine.status, counts)
            step = self.machine.step(decision.applied)
            engaged, since, events = decision.engaged, decision.since, decision.events
            deferred = decision.deferred
            raw = counts
        task = self.processor.step(step.status, engaged, raw, since)
        if step.status.kind == "manipulation":
            levels = self.quantizer.update(task)
        else:
            self.quantizer.reset()
            levels = self.quantizer.levels
        if levels != self._sent_levels:
            self._sent_levels = dict(levels)
            self._sent = TaskPosition(**{n: levels[d] * step for d, n, step in _DOF_FIELDS})
        word = self.scheduler.next_word(step.status, levels)
        return MasterFrame(
            step, self._sent, word, encode(word), gesture, engaged, self.armed, events, deferred
        )


def sensor_index_from_library(lib: GestureLibrary, sensors: int = 22) -> dict[Dof, int]:
    """Per DoF, the glove-frame position of the joint the library measures it on.

    Also checks that the library's gesture names are the master's and that each
    manipulation gesture drives the DoF of its name.

    Raises:
        LibraryError: a gesture the master does not know, a manipulation gesture whose
            DoF differs from its name, or a joint the glove does not have.
    """
    index: dict[Dof, int] = {}
    for name, gesture in lib.gestures.items():
        if name not in GESTURES:
            raise LibraryError(
                f"gesture {name!r} is unknown to the master state machine "
                f"(it knows {', '.join(GESTURES)})",
                source=lib.source,
            )
        if gesture.motion is None:
            continue
        dof = MANIPULATION_GESTURES.get(name)
        if dof is None or gesture.motion.dof != dof.value:
            raise LibraryError(
                f"gesture {name!r} drives {gesture.motion.dof}; the master expects the "
                "manipulation gesture of a DoF to carry the DoF's name",
                source=lib.source,
            )
        try:
            index[dof] = sensor_index(gesture.motion.measured_on, sensors)
        except KeyError as exc:
            raise LibraryError(
                f"gesture {name!r}: measured_on {gesture.motion.measured_on!r}: {exc.args[0]}",
                source=lib.source,
            ) from None
    return index
