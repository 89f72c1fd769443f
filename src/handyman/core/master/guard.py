"""The master's guard: what stands between the recognised gestures and the literal table.

The master state machine (:mod:`handyman.core.master.machine`) is a literal table and takes every
admissible gesture at once. A person does not hold still between postures, so the guard
decides, frame by frame, which gesture the table gets (``docs/state-machines.md``,
"Guard"):

* **Arming.** After start and after every reset the table gets nothing (the master sends
  standby) until standby has been held for ``arm`` seconds.
* **Dwell.** A state change through a static gesture (a formation, a grasp, a release to a
  formation or to standby) waits until that gesture has been held for ``dwell`` seconds: a
  shape passed through for a frame or two commits nothing. Frames without a gesture whose
  posture (:mod:`handyman.core.posture`) is the gesture's keep the count going; any other
  gesture or posture restarts it.
* **Entry.** A manipulation gesture is recognised only while its joint moves, so entering
  a manipulation (from the grasp, or switching type) needs the manipulation's *posture*
  held still for ``dwell`` seconds first; the first stroke frame after that enters. Moving
  into the posture therefore commands nothing. "Still" is no manipulation recognised, or
  the manipulation recognised while its measured joint's count has not moved over the
  estimator's shortest window (:data:`STILL_SPAN`): the estimator's lag after the move
  into the posture, which moves that joint too. A static posture nested in the
  manipulation's (:attr:`handyman.core.posture.PostureMatcher.nested`: the pistol grasp in
  PG's) is that posture held: the grasp's own dwell is PG's hold, and the pull enters
  from the grasp's straight index at once.
* **Clutch.** The DoF follows its joint only on frames the manipulation is recognised
  (and, with ``clutch = button``, the wrist button is held). When the clutch engages, the
  joint's motion since the stroke began counts too: a lookback of the rate estimator's
  delay (:func:`handyman.core.features.rate_delay_frames`), never before the posture was held,
  the button pressed, or the last engaged frame.
* **Follow.** In a manipulation state, on frames the recogniser reports nothing while
  the running type's posture is held (a pause between strokes, a dropout within one),
  the command keeps following: a stroke that was engaged stays engaged until its joint
  is still; a joint at rest engages again as soon as its count leaves the count it rested
  on by :data:`FOLLOW_COUNTS` while the other finger angles stay within
  :data:`FOLLOW_OTHERS` (a displacement detector: the glove shows a slow stroke's start
  well before any rate estimate can rise above the noise). The recogniser still decides
  which type runs; the detector only continues it.
* **No stuck states.** In a grasp or manipulation state, ``stuck_timeout`` seconds in which
  nothing is recognised (no gesture, no posture admissible there) return the master to
  standby, disarmed; the task position holds until then.
* **A glove that does not match.** No standby recognised within ``mismatch`` seconds of the
  start: a :attr:`GuardEvent.GLOVE_MISMATCH`, once. With the button clutch, a source that
  reports no button: a :attr:`GuardEvent.NO_BUTTON`, once (nothing can be manipulated).

Pure: frames in (recognised gesture, raw counts, button), decisions out. Durations are
turned into frames with the glove's rate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from operator import itemgetter
from typing import TYPE_CHECKING, Any

from ..features import ANGLE_INPUTS, RATE_WINDOW, RATE_WINDOWS, RELEASE_WINDOW, rate_delay_frames
from ..posture import PostureMatcher
from ..vocabulary import Dof
from .machine import MANIPULATION_GESTURES, TRANSITIONS, MasterState, MasterStatus

if TYPE_CHECKING:
    from ..gestures import GestureLibrary

__all__ = [
    "FOLLOW_COUNTS",
    "FOLLOW_ENSLAVED",
    "FOLLOW_OTHERS",
    "FOLLOW_WINDOW",
    "GAP",
    "MAX_ARM",
    "MAX_DWELL",
    "MAX_MISMATCH",
    "MAX_STUCK_TIMEOUT",
    "STILL_SPAN",
    "Clutch",
    "Decision",
    "Guard",
    "GuardConfig",
    "GuardEvent",
]

MAX_DWELL = 1.0  # s; longer makes every state change sluggish
MAX_ARM = 10.0  # s
MAX_STUCK_TIMEOUT = 9.0  # s; a state must never be held 10 s without a recognised gesture
MAX_MISMATCH = 60.0  # s
#: Longest dropout (no gesture, no posture) a held gesture or posture survives, s.
GAP = 0.05
#: Counts: a manipulation recognised while its measured joint's raw count has spanned no
#: more than this over the estimator's shortest window (``RATE_WINDOW`` frames, where that
#: window reads 0) is the estimator's lag after a motion (its longer windows keep a joint
#: moving for up to 0.5 s), not a stroke: the still hold goes on.
STILL_SPAN = 1
#: Counts: in a manipulation state, with its posture held and nothing recognised, the
#: measured joint leaving the count it rested on by this much is a stroke (the
#: displacement detector of "Follow"): a held joint's read-out toggles between two
#: adjacent counts (hysteresis and tremor, docs/gestures.md), so 2 is the smallest move
#: the glove shows that its noise does not.
FOLLOW_COUNTS = 2
#: Counts: ... while no finger angle outside the stroke's joints moved more than this (plus
#: half the stroke joint's travel, up to :data:`FOLLOW_ENSLAVED`: neighbouring fingers
#: move with it) from where the last recognised frame left it: a transition out of the
#: posture moves several joints at once.
FOLLOW_OTHERS = 3
#: Counts: how far beyond FOLLOW_OTHERS neighbouring fingers may have moved with the
#: stroke's joint (half its travel, up to this): finger enslaving moves them up to about
#: half as far (docs/glove.md), and a transition out of the posture moves them tens of
#: counts.
FOLLOW_ENSLAVED = 9
#: Frames: a stroke the detector engaged stays engaged until its joint's count has
#: spanned at most :data:`STILL_SPAN` over this many frames (the estimator's release
#: window: a slow stroke moves a count only every few frames).
FOLLOW_WINDOW = RATE_WINDOWS[RELEASE_WINDOW]


class Clutch(Enum):
    """What, beyond the recognised manipulation, lets the command follow the joint."""

    NONE = "none"  # the recognised manipulation alone
    BUTTON = "button"  # and the glove's wrist button held (a dead-man switch)


class GuardEvent(Enum):
    """What the guard reports; the value is the event's name in the master's log."""

    ARMED = "armed"
    GLOVE_MISMATCH = "glove_mismatch"
    STUCK_TIMEOUT = "stuck_timeout"
    NO_BUTTON = "no_button"  # the clutch is the button, but the source does not report one


@dataclass(frozen=True)
class GuardConfig:
    """The guard's timers, in seconds (0 turns one off), and its clutch.

    Attributes:
        dwell: a committing state change waits until its gesture (or, to enter a
            manipulation, its posture held still) has lasted this long; 0..1 s (default
            0.25, chosen on the design subjects: ``docs/state-machines.md``).
        arm: standby held this long arms the master after start and after every reset;
            0..10 s (default 1).
        stuck_timeout: a grasp or manipulation state with nothing recognised for this long
            returns to standby, disarmed; 0..9 s (default 3).
        mismatch: no standby recognised this long after the start: the glove does not
            match the library (reported once); 0..60 s (default 5).
        clutch: :class:`Clutch` (default none).
        posture: the strength from which a posture counts as held
            (:class:`~handyman.core.posture.PostureMatcher`), in 0..1 (default 0.2: above the
            0.15 that ``handyman gestures check`` lets two gestures admissible in one state
            reach together, so two such postures rarely both hold; 0.5 refuses many of the
            design subjects' real holds, ``docs/state-machines.md``).
    """

    dwell: float = 0.25
    arm: float = 1.0
    stuck_timeout: float = 3.0
    mismatch: float = 5.0
    clutch: Clutch = Clutch.NONE
    posture: float = 0.2

    def __post_init__(self) -> None:
        for name, hi in (
            ("dwell", MAX_DWELL),
            ("arm", MAX_ARM),
            ("stuck_timeout", MAX_STUCK_TIMEOUT),
            ("mismatch", MAX_MISMATCH),
        ):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and 0.0 <= v <= hi):
                raise ValueError(f"{name} must be in 0..{hi:g} s, got {v!r}")
        if (
            not (isinstance(self.posture, int | float) and math.isfinite(self.posture))
            or not 0.0 <= self.posture <= 1.0
        ):
            raise ValueError(f"posture must be in 0..1, got {self.posture!r}")
        if not isinstance(self.clutch, Clutch):
            raise ValueError(
                f"clutch must be one of {', '.join(c.value for c in Clutch)}, got {self.clutch!r}"
            )

    def frames(self, seconds: float, rate: float) -> int:
        """``seconds`` at ``rate`` Hz as a whole number of frames (0 stays 0, else >= 1)."""
        return 0 if seconds == 0 else max(1, round(seconds * rate))

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "dwell": self.dwell,
            "arm": self.arm,
            "stuck_timeout": self.stuck_timeout,
            "mismatch": self.mismatch,
            "clutch": self.clutch.value,
            "posture": self.posture,
        }


_NO_EVENTS: tuple[GuardEvent, ...] = ()


@dataclass(frozen=True)
class Decision:
    """What the guard makes of one frame.

    Attributes:
        applied: the gesture the state machine gets (None: nothing).
        engaged: the DoF whose command follows its joint on this frame, else None.
        since: when the clutch engages on this frame, the raw frame whose count is the
            stroke's start (the lookback); None to start from this frame's count.
        deferred: the recognised gesture was held back (dwell, entry, arming, clutch).
        events: what happened on this frame.
    """

    applied: str | None
    engaged: Dof | None = None
    since: Any = None
    deferred: bool = False
    events: tuple[GuardEvent, ...] = _NO_EVENTS


_NOTHING = Decision(None)


class Guard:
    """The guard's state; call :meth:`decide` once per frame, before the state machine.

    Args:
        library: the gesture library (postures and gesture kinds).
        rate: the glove's frame rate, Hz (turns the config's seconds into frames).
        config: timers and clutch.
        sensors: the glove frame's width (22 or 18), to find the angle sensors.
    """

    def __init__(
        self,
        library: GestureLibrary,
        rate: float,
        config: GuardConfig | None = None,
        sensors: int = 22,
    ) -> None:
        from ..sensors import sensor_index

        if not (math.isfinite(rate) and rate > 0):
            raise ValueError(f"rate must be positive, got {rate}")
        self.config = config or GuardConfig()
        self.rate = rate
        c = self.config
        self.dwell_frames = c.frames(c.dwell, rate)
        self.arm_frames = c.frames(c.arm, rate)
        self.stuck_frames = c.frames(c.stuck_timeout, rate)
        self.mismatch_frames = c.frames(c.mismatch, rate)
        self.lookback = math.ceil(rate_delay_frames())  # frames
        self.gap_frames = c.frames(GAP, rate)
        self.postures = PostureMatcher(library, c.posture)
        self._names = self.postures.names
        self._index = {name: i for i, name in enumerate(self._names)}
        self._plans = {state: self.postures.plans(state.value) for state in MasterState}
        self._kind = {state: state.kind for state in MasterState}
        self._static = frozenset(n for n, g in library.gestures.items() if g.motion is None)
        # A static posture nested in one manipulation's (the pistol grasp in PG's) holds
        # that manipulation's posture too, also in states where it is not a candidate.
        pairs = self.postures.nested
        self._nested = {
            s: m for s, m in pairs if sum(1 for t, _ in pairs if t == s) == 1
        }  # static index -> manipulation index
        # Per manipulation gesture (index): its measured joint's column in the raw frame.
        self._measured = {
            self._index[n]: sensor_index(g.motion.measured_on, sensors)
            for n, g in library.gestures.items()
            if g.motion is not None
        }
        self._angles = itemgetter(*[sensor_index(j, sensors) for j in ANGLE_INPUTS])
        # Per manipulation gesture (index): the places among ANGLE_INPUTS of the joints its
        # strokes move (the follow detector's "other fingers" are the rest).
        self._stroke_angles = {
            self._index[n]: frozenset(
                ANGLE_INPUTS.index(j)
                for j in (g.motion.measured_on, *(j for j, _ in g.motion.joints))
                if j in ANGLE_INPUTS
            )
            for n, g in library.gestures.items()
            if g.motion is not None
        }
        self._button = c.clutch is Clutch.BUTTON
        self.standby_seen = False  # standby recognised since the start
        self.button_missing = False  # reported that the source has no wrist button
        self.mismatch_reported = False
        self.frame = 0
        self.deferred = 0
        self.stuck_timeouts = 0
        self.reset()

    def reset(self) -> None:
        """Disarm and forget every run (the mismatch report stays once per session)."""
        self.armed = self.arm_frames == 0
        self._run: str | None = None  # static evidence: the gesture or posture held
        self._run_start = self._run_last = -1  # its first and last frame
        self._steady: int = -1  # manipulation posture held still (gesture index)
        self._steady_start = self._steady_last = -1
        self._hold: int = -1  # manipulation posture held, moving or not
        self._hold_start = 0
        self._stuck = 0
        self._engaged: Dof | None = None  # engaged on the previous frame
        self._last_engaged: dict[Dof, int] = {}  # last frame each DoF was engaged
        self._pressed_since: int | None = None
        self._ring: list[Any] = [None] * (max(self.lookback, FOLLOW_WINDOW - 1) + 1)
        self._held = (-1, -1)  # the postures held on the previous frame (hysteresis)
        self._rest: Any = None  # follow: the counts of the frame the hand rested on
        self._ref: Any = None  # follow: the counts of the running manipulation's last frame
        self._ref_angles: Any = None  # and their finger angles (None: not taken yet)

    def decide(
        self,
        gesture: str | None,
        raw: Any,
        button: bool | None,
        status: MasterStatus,
        counts: Any = None,
    ) -> Decision:
        """One frame: the recognised ``gesture`` (in ``status``), its raw counts (sensors,)
        and the wrist button (None: unknown) → what the state machine and the displacement
        processor get. ``counts``: the frame despiked
        (:class:`~handyman.core.features.Despiker`), which the joint tests and the lookback
        read (default ``raw``); postures are matched on ``raw``."""
        n = self.frame
        self.frame = n + 1
        counts = raw if counts is None else counts
        self._ring[n % len(self._ring)] = counts
        state = status.state
        manipulating_gesture = gesture is not None and gesture not in self._static
        # Postures, only where they are used: the static one on frames without a gesture
        # (a recognised static gesture is its own posture), the manipulation one in grasp
        # and manipulation states, except on frames that continue the engaged stroke.
        static_plan, manip_plan = self._plans[state]
        angles: Any = None
        if gesture is None:
            angles = self._angles(raw.tolist() if hasattr(raw, "tolist") else list(raw))
            static_i = self.postures.held_family(static_plan, angles, self._held[0], counts=True)
        else:
            static_i = self._index[gesture] if not manipulating_gesture else -1
        continuing = (
            gesture is not None
            and manipulating_gesture
            and self._engaged is MANIPULATION_GESTURES[gesture]
        )
        if not manip_plan.gestures:
            manip_i = -1
        elif continuing:
            manip_i = self._held[1]
        else:
            if angles is None:
                angles = self._angles(raw.tolist() if hasattr(raw, "tolist") else list(raw))
            manip_i = self.postures.held_family(manip_plan, angles, self._held[1], counts=True)
        self._held = (static_i, manip_i)
        static_p = self._names[static_i] if static_i >= 0 else None
        events: list[GuardEvent] = []

        # Runs: the static gesture (or, without a gesture, the static posture) held, and
        # the manipulation posture held still (no manipulation recognised). A frame with
        # nothing at all (a dropout) keeps a run for up to `gap` frames; a contrary
        # gesture or posture ends it. Motion (a manipulation recognised) ends the still
        # hold; a stroke may enter within `gap` frames of its end, so one that the
        # recogniser first took for another type for a frame or two still enters.
        gap = self.gap_frames
        evidence = gesture if gesture in self._static else static_p if gesture is None else None
        if evidence is not None:
            if evidence == self._run and n - self._run_last <= gap + 1:
                self._run_last = n
            else:
                self._run, self._run_start, self._run_last = evidence, n, n
        elif manipulating_gesture or n - self._run_last > gap:
            self._run = None
        held_m = self._nested.get(static_i, -1) if manip_i < 0 else manip_i
        steady_before = (
            self._steady if n - self._steady_last <= gap + 1 else -1,
            self._steady_last - self._steady_start + 1,
        )
        still = (
            held_m >= 0
            and gesture is not None
            and self._index[gesture] == held_m
            and self._joint_still(held_m, n)
        )
        if manipulating_gesture and not still:
            pass  # motion: the still hold stops growing; the stroke may enter just after it
        elif held_m >= 0:
            if held_m == self._steady and n - self._steady_last <= gap + 1:
                self._steady_last = n
            else:
                self._steady, self._steady_start, self._steady_last = held_m, n, n
        elif n - self._steady_last > gap:
            self._steady = -1
        if held_m != self._hold:
            self._hold, self._hold_start = held_m, n
        if self._button:
            if button is None and not self.button_missing:
                self.button_missing = True
                events.append(GuardEvent.NO_BUTTON)
            if button:
                if self._pressed_since is None:
                    self._pressed_since = n
            else:
                self._pressed_since = None

        if gesture == "standby":
            self.standby_seen = True
        elif (
            not self.standby_seen
            and not self.mismatch_reported
            and self.mismatch_frames
            and self.frame >= self.mismatch_frames
        ):
            self.mismatch_reported = True
            events.append(GuardEvent.GLOVE_MISMATCH)

        # Stuck: nothing recognised in a grasp or manipulation state.
        if self._kind[state] in ("grasp", "manipulation") and self.stuck_frames:
            if gesture is None and static_i < 0 and manip_i < 0:
                self._stuck += 1
            else:
                self._stuck = 0
            if self._stuck >= self.stuck_frames:
                self.stuck_timeouts += 1
                events.append(GuardEvent.STUCK_TIMEOUT)
                self.reset()
                return Decision("standby", events=tuple(events))
        else:
            self._stuck = 0

        if not self.armed:
            if self._run == "standby" and self._run_length(n) >= self.arm_frames:
                self.armed = True
                events.append(GuardEvent.ARMED)
                return Decision("standby", events=tuple(events))
            held_back = gesture is not None and gesture != "standby"  # standby is a no-op here
            return self._done(Decision(None, deferred=held_back, events=tuple(events)))

        running = status.manipulation
        if running is None:
            self._ref = self._rest = None
        elif gesture == running.value:
            self._ref, self._rest = counts, None  # the hand as the running stroke left it
            self._ref_angles = None  # its finger angles, taken when first needed
        # Follow on frames without a gesture, and on frames of the static posture nested in
        # the running manipulation's (the pistol grasp's still index is PG's pause).
        if running is not None and (
            gesture is None or self._nested.get(static_i, -1) == self._index[running.value]
        ):
            # a frame the despiker changed (a suspected spike) starts no stroke
            suspect = counts is not raw
            decision = self._follow(running, counts, n, suspect, None if suspect else angles)
            if gesture is not None and decision.engaged is None:
                decision = self._armed(
                    gesture, status, state, manipulating_gesture, steady_before, n
                )
        else:
            decision = self._armed(gesture, status, state, manipulating_gesture, steady_before, n)
        if events:
            decision = Decision(
                decision.applied, decision.engaged, decision.since, decision.deferred, tuple(events)
            )
        return self._done(decision)

    def _follow(
        self, dof: Dof, raw: Any, n: int, suspect: bool = False, angles: Any = None
    ) -> Decision:
        """A frame without the running manipulation ``dof`` recognised (no gesture, or the
        static posture nested in its) (module docstring, "Follow"); ``raw``: the frame's
        despiked counts, ``angles``: its finger angles when already taken."""
        ref = self._ref
        if ref is None or (self._button and self._pressed_since is None):
            self._rest = None
            return _NOTHING
        name = dof.value
        g = self._index[name]
        # A finger outside the stroke's joints moved away from where the last recognised
        # frame left it: the hand is leaving or re-forming, not stroking. Nothing more is
        # followed until the recogniser sees the manipulation again.
        before = self._ref_angles
        if before is None:
            before = self._ref_angles = self._angles(
                ref.tolist() if hasattr(ref, "tolist") else list(ref)
            )
        if angles is None:
            angles = self._angles(raw.tolist() if hasattr(raw, "tolist") else list(raw))
        skip = self._stroke_angles[g]
        col = self._measured[g]
        # Neighbouring fingers move with the stroke's (enslaving): they may have moved half
        # the stroke joint's own travel since the reference more, up to FOLLOW_ENSLAVED.
        travel = abs(int(raw[col]) - int(ref[col]))
        allowed = FOLLOW_OTHERS + min(travel / 2, FOLLOW_ENSLAVED)
        if any(
            abs(a - b) > allowed
            for i, (a, b) in enumerate(zip(angles, before, strict=True))
            if i not in skip
        ):
            self._ref = self._rest = None
            return _NOTHING
        if self._engaged is dof:
            if not self._joint_still(g, n, FOLLOW_WINDOW):
                return Decision(name, engaged=dof)
            self._rest = None
        if self._rest is None:
            self._rest = raw
            return _NOTHING
        rest = self._rest
        if suspect or abs(int(raw[col]) - int(rest[col])) < FOLLOW_COUNTS:
            return _NOTHING
        self._rest = None
        return Decision(name, engaged=dof, since=rest)

    def _joint_still(self, g: int, n: int, window: int = RATE_WINDOW) -> bool:
        """Manipulation ``g``'s measured joint spanned at most :data:`STILL_SPAN` counts
        over the ``window`` frames up to frame ``n``."""
        if n < window - 1:
            return False
        col, ring = self._measured[g], self._ring
        counts = [int(ring[(n - k) % len(ring)][col]) for k in range(window)]
        return max(counts) - min(counts) <= STILL_SPAN

    def _run_length(self, n: int) -> int:
        """Frames the static run has lasted, when it is seen on frame ``n``; else 0."""
        return n - self._run_start + 1 if self._run is not None and self._run_last == n else 0

    def _done(self, decision: Decision) -> Decision:
        self._engaged = decision.engaged
        if decision.engaged is not None:
            self._last_engaged[decision.engaged] = self.frame - 1
        if decision.deferred:
            self.deferred += 1
        return decision

    def _armed(
        self,
        gesture: str | None,
        status: MasterStatus,
        state: MasterState,
        manipulating_gesture: bool,
        steady_before: tuple[int, int],
        n: int,
    ) -> Decision:
        if gesture is None:
            return _NOTHING
        target = TRANSITIONS.get((state, gesture))
        if target is None:
            return Decision(gesture)  # not admissible: the machine counts it, nothing changes
        if not manipulating_gesture:
            if target is state or self._run_length(n) >= self.dwell_frames:
                return Decision(gesture)
            return Decision(None, deferred=True)
        dof = MANIPULATION_GESTURES[gesture]
        pressed = not self._button or self._pressed_since is not None
        continuing = status.manipulation is dof  # set only in manipulation states
        if not pressed:
            return Decision(None, deferred=True)
        if not continuing and self.dwell_frames:
            index = self._index[gesture]
            held, length = steady_before
            if held != index or length < self.dwell_frames:
                return Decision(None, deferred=True)
        if self._engaged is dof:
            return Decision(gesture, engaged=dof)
        return Decision(gesture, engaged=dof, since=self._since(gesture, dof, n))

    def _since(self, gesture: str, dof: Dof, n: int) -> Any:
        """The raw frame the engaging stroke counts from (None: this frame)."""
        # Not before the posture was taken (no posture now: no lookback at all).
        held = self._hold == self._index[gesture]
        start = max(n - self.lookback, self._hold_start) if held else n
        if self._pressed_since is not None:
            start = max(start, self._pressed_since)
        last = self._last_engaged.get(dof)
        if last is not None:
            start = max(start, last)
        return None if start >= n else self._ring[start % len(self._ring)]
