"""What the coach says about one frame: per joint, per rate, per rule and for the gesture."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

#: Joint names in words, for hints.
JOINT_WORDS: Mapping[str, str] = MappingProxyType(
    {
        "TBase": "thumb base",
        "TProx": "thumb proximal",
        "IBase": "index base",
        "IProx": "index proximal",
        "MBase": "middle base",
        "MProx": "middle proximal",
        "RBase": "ring base",
        "RProx": "ring proximal",
        "PBase": "pinky base",
        "PProx": "pinky proximal",
        "P2": "wrist flexion",
        "P3": "wrist abduction",
    }
)


@dataclass(frozen=True)
class JointAdvice:
    """One posture joint of the target.

    Attributes:
        joint: the joint (an angle input name).
        value: the current count.
        labels: the labels the target accepts here.
        label: the best of them: the one with the largest membership, or, when none has
            any, the nearest.
        membership: that label's degree.
        inside: ``membership > 0``: the value lies inside the label's support.
        support: the label's support (lo, hi), counts.
        core: where its membership is 1 (lo, hi): the peak of a triangle.
        direction: ``"flex"`` (raise the counts) or ``"extend"`` (lower them) towards
            full membership; None at full membership.
        to_support: counts to the nearest point of positive membership (0 inside).
        to_core: counts to the nearest point of full membership (0 there).
        goal: outside the support, the nearest whole count with positive membership;
            None inside.
    """

    joint: str
    value: float
    labels: tuple[str, ...]
    label: str
    membership: float
    inside: bool
    support: tuple[float, float]
    core: tuple[float, float]
    direction: str | None
    to_support: float
    to_core: float
    goal: float | None

    def hint(self) -> str:
        """What to do, in words."""
        words = JOINT_WORDS.get(self.joint, self.joint)
        if self.inside:
            if self.direction is None or self.to_core < 1.0:
                return "ok"
            where = "ok" if self.membership >= 0.5 else "near the edge"
            return f"{where} ({self.direction} {self.to_core:.0f} to its peak)"
        assert self.goal is not None and self.direction is not None
        by = abs(self.goal - self.value)
        bound = "or more" if self.direction == "flex" else "or less"
        unit = "count" if by == 1 else "counts"
        return f"{self.direction} {words} by {by:g} {unit} (to {self.goal:g} {bound})"

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "joint": self.joint,
            "value": self.value,
            "labels": list(self.labels),
            "label": self.label,
            "membership": self.membership,
            "inside": self.inside,
            "support": list(self.support),
            "core": list(self.core),
            "direction": self.direction,
            "to_support": self.to_support,
            "to_core": self.to_core,
            "goal": self.goal,
            "hint": self.hint(),
        }


@dataclass(frozen=True)
class RateAdvice:
    """One rate a gesture's rules test: a manipulation's moving rates, or a ``still`` joint.

    Attributes:
        joint: the joint (``TProx``; the input is ``D_TProx``).
        rate: the current rate, counts/s.
        sign: the direction the joint must move for the pattern the frame is closer to:
            +1 (raise the counts) or -1; 0 for a joint that must be held still.
        membership: the largest degree of the rate sets of that direction (the still
            set's degree for sign 0).
        firing: ``membership > 0``.
        low, high: the slowest and fastest speeds (counts/s) a set of that direction
            covers.
        partner: the first tested joint (the pattern's reference), or None for it.
        same: whether this joint moves the same way as the partner.
    """

    joint: str
    rate: float
    sign: int
    membership: float
    firing: bool
    low: float
    high: float
    partner: str | None
    same: bool

    def hint(self) -> str:
        """What to do, in words."""
        if self.firing:
            return "ok"
        words = JOINT_WORDS.get(self.joint, self.joint)
        speed = abs(self.rate)
        if self.sign == 0:
            return f"hold {words} still: at most {self.high:g} counts/s"
        if speed < self.low:
            return f"move {words} faster: at least {self.low:g} counts/s"
        if speed > self.high:
            return f"move {words} slower: at most {self.high:g} counts/s"
        if self.partner is None:
            return f"move {words} the other way"
        how = "with" if self.same else "against"
        return f"move {words} the other way ({how} {self.partner})"

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "joint": self.joint,
            "rate": self.rate,
            "sign": self.sign,
            "membership": self.membership,
            "firing": self.firing,
            "low": self.low,
            "high": self.high,
            "hint": self.hint(),
        }


@dataclass(frozen=True)
class RuleAdvice:
    """The target's closest rule.

    Attributes:
        number: its 1-based position among the target's rules
            (:meth:`~handyman.core.gestures.GestureLibrary.rules_for`).
        strength: its firing strength.
        text: the rule in words.
        limiting: the input whose term decides its strength.
        limiting_degree: that term's degree.
    """

    number: int
    strength: float
    text: str
    limiting: str
    limiting_degree: float

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "number": self.number,
            "strength": self.strength,
            "text": self.text,
            "limiting": self.limiting,
            "limiting_degree": self.limiting_degree,
        }


@dataclass(frozen=True)
class GestureAdvice:
    """How one frame compares with a target gesture (see the module docstring).

    Attributes:
        target: the target gesture.
        state: the master state the recognition was made in (None: every gesture).
        admissible: whether the target may be recognised in ``state`` at all.
        joints: the posture joints the target constrains, in input order.
        rates: the tested rates (a manipulation's moving rates, then the still joints).
        strength: the target's output-set strength, its best rule's: the closeness, 0..1.
        posture: the best rule's strength counting its posture terms only (a
            manipulation held still has ``strength`` 0 but can have a full posture).
        rules_fired: target rules with positive strength.
        rules_total: the target's rules.
        rule: its closest rule.
        firing: other gestures whose output sets fire in ``state``, strongest first.
        recognised: what the fuzzy recogniser reports in ``state`` (before debouncing).
        output: the crisp output there.
        ambiguous: two or more sets fired.
    """

    target: str
    state: str | None
    admissible: bool
    joints: tuple[JointAdvice, ...]
    rates: tuple[RateAdvice, ...]
    strength: float
    posture: float
    rules_fired: int
    rules_total: int
    rule: RuleAdvice
    firing: Mapping[str, float] = field(hash=False)
    recognised: str | None = None
    output: float = math.nan
    ambiguous: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "firing", MappingProxyType(dict(self.firing)))

    @property
    def achieved(self) -> bool:
        """The recogniser reports the target."""
        return self.recognised == self.target

    @property
    def outside(self) -> tuple[JointAdvice, ...]:
        """Posture joints outside their label's support."""
        return tuple(j for j in self.joints if not j.inside)

    @property
    def worst(self) -> str | None:
        """The input that most needs changing: the posture joint furthest outside its
        range; if the posture is inside, the first rate not in a firing set; else the
        lowest posture membership below 1; None when all is full."""
        out = self.outside
        if out:
            return max(out, key=lambda j: j.to_support).joint
        for r in self.rates:
            if not r.firing:
                return f"D_{r.joint}"
        partial = [j for j in self.joints if j.membership < 1.0]
        if partial:
            return min(partial, key=lambda j: j.membership).joint
        return None

    def hints(self) -> list[str]:
        """One line per input that is not yet right, e.g.
        ``"IProx 72 → needs 5 (10–57): extend index proximal by 16 counts (to 56 or less)"``."""
        lines = [
            f"{j.joint} {j.value:g} → needs {j.label} ({j.support[0]:.0f}–{j.support[1]:.0f}): "
            + j.hint()
            for j in self.joints
            if not j.inside
        ]
        lines += [f"D_{r.joint} {r.rate:+.0f}/s: {r.hint()}" for r in self.rates if not r.firing]
        return lines

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form (the ``recognize --explain`` line and the demo report)."""
        return {
            "target": self.target,
            "state": self.state,
            "admissible": self.admissible,
            "recognised": self.recognised,
            "achieved": self.achieved,
            "strength": self.strength,
            "posture": self.posture,
            "output": self.output,
            "ambiguous": self.ambiguous,
            "firing": dict(self.firing),
            "rules": {
                "fired": self.rules_fired,
                "total": self.rules_total,
                "closest": self.rule.as_dict(),
            },
            "worst": self.worst,
            "joints": [j.as_dict() for j in self.joints],
            "rates": [r.as_dict() for r in self.rates],
            "hints": self.hints(),
        }
