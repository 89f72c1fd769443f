"""The one-byte link word: pure encode/decode of everything the master tells the slave.

Each glove frame the master sends exactly one byte (thesis 2.1: an 8-bit UDP channel,
90 frames/s). A byte is either a *state word* (the master's task state with its
manipulation type) or a *value word* (the quantized, absolute position of one named DoF).
Every byte says what it is about on its own, so loss, duplication and reordering can delay
the slave but never make it apply a value to the wrong DoF. ``docs/protocol.md`` derives
the schedule and the resync bound from this layout.

Bit layout::

    bit    7 6 5   4 3 2 1 0
           tag     payload p
    tag 0..6       value word for DoF XR, XT, YR, YT, ZR, ZT, PG (in that order)
                   level q = p - 16, value = q * STEP[dof]; p = 0 is reserved (invalid);
                   PG takes q = 0..15 only (the trigger is never pushed), so its
                   p = 1..15 are invalid too
    tag 7          state word: p indexes STATE_WORDS (0..24); p = 25..31 are invalid

==========  =======  ===========  ============  ===============
DoF         tag      step         levels        range
==========  =======  ===========  ============  ===============
XR YR ZR    0 2 4    2 deg        -15..+15      -30..+30 deg
XT YT ZT    1 3 5    1 mm         -15..+15      -15..+15 mm
PG          6        1 mm         0..+15        0..15 mm
==========  =======  ===========  ============  ===============

Of the 256 byte values, 25 are state words, 6·31 + 16 = 202 are value words and 29 are
invalid (among them 0x00 and 0xFF, the usual patterns of a stuck or blank line).
:func:`decode` maps every byte to exactly one of :class:`StateWord`, :class:`ValueWord`
or :class:`InvalidWord`; it never raises.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from ...errors import CodecError
from ..master.machine import MasterState, MasterStatus
from ..vocabulary import Dof

__all__ = [
    "LEVELS",
    "STATE_TAG",
    "STATE_WORDS",
    "STEP",
    "InvalidWord",
    "StateWord",
    "ValueWord",
    "Word",
    "decode",
    "dequantize",
    "encode",
    "quantize",
]

STATE_TAG = 7
_PAYLOAD_BITS = 5
_PAYLOAD_MASK = (1 << _PAYLOAD_BITS) - 1
_LEVEL_OFFSET = 16  # p = q + 16

# The DoF a value word's tag names: tag = position in this tuple.
_DOF_TAGS: tuple[Dof, ...] = (Dof.XR, Dof.XT, Dof.YR, Dof.YT, Dof.ZR, Dof.ZT, Dof.PG)
_TAG_OF: Mapping[Dof, int] = MappingProxyType({d: i for i, d in enumerate(_DOF_TAGS)})

# Quantization step per DoF, in the DoF's unit (deg or mm).
STEP: Mapping[Dof, float] = MappingProxyType(
    {
        Dof.XR: 2.0,
        Dof.XT: 1.0,
        Dof.YR: 2.0,
        Dof.YT: 1.0,
        Dof.ZR: 2.0,
        Dof.ZT: 1.0,
        Dof.PG: 1.0,
    }
)

# Inclusive level range per DoF.
LEVELS: Mapping[Dof, tuple[int, int]] = MappingProxyType(
    {d: ((0, 15) if d is Dof.PG else (-15, 15)) for d in Dof}
)

S = MasterState

# State word payload → (state, manipulation type); the payload is the position here.
_STATE_TABLE: tuple[tuple[MasterState, Dof | None], ...] = (
    (S.STANDBY, None),
    (S.FORMATION2, None),
    (S.FORMATION3, None),
    (S.GRASP2, None),
    (S.GRASP3, None),
    (S.GRASP5, None),
    (S.GRASP_PISTOL, None),
    (S.MANIPULATION2, Dof.XR),
    (S.MANIPULATION2, Dof.XT),
    (S.MANIPULATION2, Dof.YR),
    (S.MANIPULATION2, Dof.YT),
    (S.MANIPULATION2, Dof.ZT),
    (S.MANIPULATION3, Dof.XR),
    (S.MANIPULATION3, Dof.XT),
    (S.MANIPULATION3, Dof.YR),
    (S.MANIPULATION3, Dof.YT),
    (S.MANIPULATION3, Dof.ZR),
    (S.MANIPULATION3, Dof.ZT),
    (S.MANIPULATION5, Dof.XR),
    (S.MANIPULATION5, Dof.XT),
    (S.MANIPULATION5, Dof.YR),
    (S.MANIPULATION5, Dof.YT),
    (S.MANIPULATION5, Dof.ZR),
    (S.MANIPULATION5, Dof.ZT),
    (S.MANIPULATION_PISTOL, Dof.PG),
)


@dataclass(frozen=True)
class StateWord:
    """The master's task state (and manipulation type) as sent on the link."""

    status: MasterStatus

    @property
    def payload(self) -> int:
        """The word's 5-bit payload (its index in :data:`STATE_WORDS`)."""
        return _STATE_INDEX[self.status]


@dataclass(frozen=True)
class ValueWord:
    """The absolute position of one DoF, as a quantization level."""

    dof: Dof
    level: int

    def __post_init__(self) -> None:
        lo, hi = LEVELS[self.dof]
        if not (isinstance(self.level, int) and lo <= self.level <= hi):
            raise CodecError(f"{self.dof.value}: level {self.level!r} outside {lo}..{hi}")

    @property
    def value(self) -> float:
        """The position in the DoF's unit (deg or mm)."""
        return dequantize(self.dof, self.level)


@dataclass(frozen=True)
class InvalidWord:
    """A byte that is not a defined word, and why."""

    byte: int
    reason: str


Word = StateWord | ValueWord

STATE_WORDS: tuple[StateWord, ...] = tuple(StateWord(MasterStatus(s, m)) for s, m in _STATE_TABLE)
_STATE_INDEX: Mapping[MasterStatus, int] = MappingProxyType(
    {w.status: i for i, w in enumerate(STATE_WORDS)}
)


def quantize(dof: Dof, value: float) -> int:
    """The level nearest to ``value`` (halves round away from zero).

    Raises:
        CodecError: ``value`` is not finite or lies outside the DoF's range by more than
            half a step.
    """
    if not math.isfinite(value):
        raise CodecError(f"{dof.value}: cannot quantize {value}")
    x = value / STEP[dof]
    level = math.floor(abs(x) + 0.5) * (1 if x >= 0 else -1)
    lo, hi = LEVELS[dof]
    if not lo <= level <= hi:
        raise CodecError(
            f"{dof.value}: {value:g} {dof.unit} is outside the link's range "
            f"{lo * STEP[dof]:g}..{hi * STEP[dof]:g} {dof.unit}"
        )
    return level


def dequantize(dof: Dof, level: int) -> float:
    """The position of ``level`` in the DoF's unit."""
    return level * STEP[dof]


def encode(word: Word) -> int:
    """The byte (0..255) of a word.

    Raises:
        CodecError: the word has no byte (a status the link does not carry).
    """
    if isinstance(word, ValueWord):
        return (_TAG_OF[word.dof] << _PAYLOAD_BITS) | (word.level + _LEVEL_OFFSET)
    if isinstance(word, StateWord):
        index = _STATE_INDEX.get(word.status)
        if index is None:
            raise CodecError(f"no state word for {word.status}")
        return (STATE_TAG << _PAYLOAD_BITS) | index
    raise CodecError(f"cannot encode {word!r}")


def decode(byte: int) -> StateWord | ValueWord | InvalidWord:
    """The word a byte (0..255) carries; undefined bytes give :class:`InvalidWord`.

    Raises:
        CodecError: ``byte`` is not an int in 0..255 (a caller bug, not line noise).
    """
    if not isinstance(byte, int) or not 0 <= byte <= 255:
        raise CodecError(f"a link byte is an int in 0..255, got {byte!r}")
    tag, payload = byte >> _PAYLOAD_BITS, byte & _PAYLOAD_MASK
    if tag == STATE_TAG:
        if payload < len(STATE_WORDS):
            return STATE_WORDS[payload]
        return InvalidWord(byte, f"state payload {payload} is undefined")
    if payload == 0:
        return InvalidWord(byte, "value payload 0 is reserved")
    dof = _DOF_TAGS[tag]
    level = payload - _LEVEL_OFFSET
    lo, hi = LEVELS[dof]
    if not lo <= level <= hi:
        return InvalidWord(byte, f"{dof.value} level {level} outside {lo}..{hi}")
    return ValueWord(dof, level)
