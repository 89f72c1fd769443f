"""The gesture coach: how close one frame is to a target gesture, and what to change.

Given the gesture library, a target gesture and one frame's 22 features (10 angles in
counts, 12 rates in counts/s), :meth:`Coach.advise` returns a :class:`GestureAdvice`:

* per joint the target constrains: the current value, the accepted labels, the
  membership of the best of them, whether the value is inside that label's support
  (positive membership) and, if not, which way to move ("flex" raises the counts,
  towards the library's "90" sets; "extend" lowers them) and how far;
* for a manipulation, per tested rate: the direction the joint must move (the pattern
  may run either way; the one the frame is closer to is chosen), whether the rate is in
  a firing set, and the speeds that fire;
* the target's rules: how many fire, and the closest one with its strength and the term
  that limits it;
* the other gestures whose output sets fire in the master state (the confusable ones)
  and what the fuzzy recogniser reports there;
* ``strength``: the target's output-set strength (its best rule), the closeness score.

Every degree and strength is read from :meth:`handyman.core.fuzzy.engine.Engine.explain` on
a FIS holding only the target's rules, and the recognition from
:class:`~handyman.core.recognizers.fuzzy.FuzzyRecognizer`; this module adds only the geometry of the
sets (where their supports and peaks are) and words. It is pure: no clock, no I/O.
:func:`render` turns an advice into fixed-width text for a terminal or a file.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

from ..core.features import ANGLE_INPUTS, FEATURE_NAMES
from ..core.fuzzy.system import FIS
from ..core.recognizers.fuzzy import FuzzyRecognizer

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..core.fuzzy.engine import Engine, Explanation, RuleTrace
    from ..core.fuzzy.system import MembershipFunction
    from ..core.gestures import Gesture, GestureLibrary
    from ..core.recognizers.fuzzy import Recognition

__all__ = [
    "JOINT_WORDS",
    "Coach",
    "GestureAdvice",
    "JointAdvice",
    "Practice",
    "RateAdvice",
    "RuleAdvice",
    "Task",
    "TaskResult",
    "check_gesture",
    "describe_gesture",
    "expected_gesture",
    "practice_state",
    "render",
    "summary_lines",
]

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


def _support(mf: MembershipFunction) -> tuple[float, float]:
    p = mf.params
    return float(p[0]), float(p[-1])


def _core(mf: MembershipFunction) -> tuple[float, float]:
    p = mf.params
    return (float(p[1]), float(p[1])) if mf.type == "trimf" else (float(p[1]), float(p[2]))


def _goal(mf: MembershipFunction, x: float) -> float:
    """The whole count nearest to ``x`` with positive membership (x outside the support).
    An open edge (a < b) has degree 0 at the edge; a shoulder (a == b) has degree 1."""
    p = mf.params
    lo, hi = float(p[0]), float(p[-1])
    if x <= lo:
        return lo if p[0] == p[1] else float(math.floor(lo) + 1)
    return hi if p[-1] == p[-2] else float(math.ceil(hi) - 1)


def _peak(mf: MembershipFunction) -> float:
    lo, hi = _core(mf)
    return (lo + hi) / 2.0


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


def check_gesture(library: GestureLibrary, name: str) -> str:
    """``name`` if the library has it, else a :class:`LibraryError` listing the names."""
    return library.gesture(name).name


def practice_state(library: GestureLibrary, name: str, mode: int = 3) -> str:
    """The master state in which an operator performs gesture ``name`` in finger ``mode``:
    a manipulation in ``grasp{mode}`` when it is admissible there, anything else (and a
    manipulation not used in that mode) in the first state that admits it (standby for
    the open hand, formations and the five-finger and pistol grasps; the formation for
    the two- and three-finger grasps)."""
    g = library.gesture(name)
    if g.motion is not None and f"grasp{mode}" in g.admissible:
        return f"grasp{mode}"
    return g.admissible[0]


def expected_gesture(
    library: GestureLibrary,
    label: str | None,
    features: ArrayLike,
    threshold: float | None = None,
) -> str | None:
    """The gesture a labelled frame should be recognised as, or None: ``label`` if it is a
    gesture and, for a manipulation, its tested joints move at ``threshold`` counts/s or
    faster (default: where the rate sets start,
    :func:`~handyman.apps.experiments.motion_threshold`). While a manipulation's posture is
    held still no gesture is the right answer; the evaluation counts frames the same way.
    """
    from .experiments import gesture_expected

    if label is None or label not in library.gestures:
        return None
    x = np.asarray(features, dtype=np.float64)[None]  # (1, 22)
    return label if gesture_expected(library, label, x, threshold)[0] else None


class Coach:
    """Advice for frames against target gestures of one library.

    Args:
        library: the gesture library.
        recognizer: the fuzzy recogniser of the same library used for the recognition
            and the firing sets (default: a new one, without debouncing).

    Each target's explaining engine (a FIS of only its rules) is built on first use and
    kept.
    """

    def __init__(self, library: GestureLibrary, recognizer: FuzzyRecognizer | None = None) -> None:
        self.library = library
        self.recognizer = recognizer or FuzzyRecognizer(library, prepare=False)
        self._engines: dict[str, Engine] = {}
        self._sets = {v.name: {mf.name: mf for mf in v.mfs} for v in library.inputs}

    def engine(self, target: str) -> Engine:
        """The engine whose rules are exactly the target's."""
        eng = self._engines.get(target)
        if eng is None:
            lib = self.library
            fis = FIS(
                name=f"{lib.name}-{target}",
                inputs=lib.inputs,
                outputs=(lib.output,),
                rules=lib.rules_for(check_gesture(lib, target)),
            )
            eng = self._engines[target] = fis.engine()
        return eng

    def explain(self, target: str, features: ArrayLike) -> Explanation:
        """The engine's trace of the frame through the target's rules."""
        return self.engine(target).explain(np.asarray(features, dtype=np.float64))

    def advise(
        self,
        target: str,
        features: ArrayLike,
        state: str | None = None,
        recognition: Recognition | None = None,
    ) -> GestureAdvice:
        """The advice for one (22,) frame against ``target`` in master ``state``.

        Args:
            target: the gesture to reach.
            features: (22,) features in :data:`~handyman.core.features.FEATURE_NAMES` order.
            state: the master state (None: every gesture admissible).
            recognition: the fuzzy recogniser's result for this frame and state, if the
                caller has it (else it is computed here).
        """
        lib = self.library
        g = lib.gesture(target)
        x = np.asarray(features, dtype=np.float64)
        if x.shape != (len(FEATURE_NAMES),):
            raise ValueError(f"features must have shape ({len(FEATURE_NAMES)},), got {x.shape}")
        ex = self.explain(target, x)
        if recognition is None:
            recognition = self.recognizer.step(x, state)
        joints = tuple(self._joint(ex, j, g.posture[j]) for j in ANGLE_INPUTS if j in g.posture)
        rates = self._rates(ex, g)
        rule = _closest(ex.rules)
        angle_terms = len(ANGLE_INPUTS)
        posture = max(
            (
                min((t for t in r.terms[:angle_terms] if t is not None), default=1.0)
                for r in ex.rules
            ),
            default=0.0,
        )
        strength = max((r.strength for r in ex.rules), default=0.0)
        firing = {
            n: float(s)
            for n, s in sorted(recognition.strengths.items(), key=lambda kv: -kv[1])
            if s > 0 and n != target
        }
        return GestureAdvice(
            target=target,
            state=state,
            admissible=g.admissible_in(state),
            joints=joints,
            rates=rates,
            strength=strength,
            posture=float(posture),
            rules_fired=sum(1 for r in ex.rules if r.strength > 0),
            rules_total=len(ex.rules),
            rule=RuleAdvice(
                number=rule.number,
                strength=rule.strength,
                text=rule.text,
                limiting=ex.input_names[rule.limiting_input],
                limiting_degree=float(rule.terms[rule.limiting_input] or 0.0),
            ),
            firing=firing,
            recognised=recognition.candidate,
            output=float(recognition.output),
            ambiguous=bool(recognition.ambiguous),
        )

    def _joint(self, ex: Explanation, joint: str, labels: Sequence[str]) -> JointAdvice:
        value = ex.input_values[ex.input_names.index(joint)]
        degrees = [ex.degree(joint, lbl) for lbl in labels]
        mfs = [self._sets[joint][lbl] for lbl in labels]
        if max(degrees) > 0:
            k = int(np.argmax(degrees))  # first on ties: the prototype's label
        else:
            k = min(range(len(mfs)), key=lambda i: _distance(value, _support(mfs[i])))
        mf, mu = mfs[k], degrees[k]
        core = _core(mf)
        inside = mu > 0
        direction = None
        if value < core[0]:
            direction = "flex"
        elif value > core[1]:
            direction = "extend"
        if mu >= 1.0:
            direction = None
        return JointAdvice(
            joint=joint,
            value=value,
            labels=tuple(labels),
            label=labels[k],
            membership=mu,
            inside=inside,
            support=_support(mf),
            core=core,
            direction=direction,
            to_support=0.0 if inside else _distance(value, _support(mf)),
            to_core=0.0 if mu >= 1.0 else _distance(value, core),
            goal=None if inside else _goal(mf, value),
        )

    def _rates(self, ex: Explanation, g: Gesture) -> tuple[RateAdvice, ...]:
        return self._moving(ex, g) + tuple(self._still(ex, j) for j in g.still)

    def _still(self, ex: Explanation, joint: str) -> RateAdvice:
        name = f"D_{joint}"
        still = [(n, mf) for n, mf in self._sets[name].items() if _peak(mf) == 0]
        mu = max((ex.degree(name, n) for n, _ in still), default=0.0)
        feet = [abs(v) for _, mf in still for v in _support(mf)]
        return RateAdvice(
            joint=joint,
            rate=ex.input_values[ex.input_names.index(name)],
            sign=0,
            membership=mu,
            firing=mu > 0,
            low=0.0,
            high=min(feet, default=0.0),
            partner=None,
            same=True,
        )

    def _moving(self, ex: Explanation, g: Gesture) -> tuple[RateAdvice, ...]:
        if g.motion is None:
            return ()
        motion = g.motion
        ref = motion.rates[0]

        def sets(j: str, sign: int) -> list[tuple[str, MembershipFunction]]:
            return [(name, mf) for name, mf in self._sets[f"D_{j}"].items() if sign * _peak(mf) > 0]

        def degree(j: str, sign: int) -> float:
            return max((ex.degree(f"D_{j}", name) for name, _ in sets(j, sign)), default=0.0)

        def score(s: int) -> float:
            return min(degree(j, s * motion.direction(j)) for j in motion.rates)

        rate = {j: ex.input_values[ex.input_names.index(f"D_{j}")] for j in motion.rates}
        lead = sum(motion.direction(j) * rate[j] for j in motion.rates)
        s_pos, s_neg = score(1), score(-1)
        pattern = 1 if s_pos > s_neg or (s_pos == s_neg and lead >= 0) else -1
        out = []
        for j in motion.rates:
            sign = pattern * motion.direction(j)
            chosen = sets(j, sign)
            feet = [abs(v) for _, mf in chosen for v in _support(mf)]
            mu = degree(j, sign)
            out.append(
                RateAdvice(
                    joint=j,
                    rate=rate[j],
                    sign=sign,
                    membership=mu,
                    firing=mu > 0,
                    low=min(feet, default=0.0),
                    high=max(feet, default=0.0),
                    partner=None if j == ref else ref,
                    same=motion.direction(j) == motion.direction(ref),
                )
            )
        return tuple(out)


def _distance(x: float, interval: tuple[float, float]) -> float:
    lo, hi = interval
    return lo - x if x < lo else (x - hi if x > hi else 0.0)


def _closest(rules: Sequence[RuleTrace]) -> RuleTrace:
    """The strongest rule; among equals (all 0, say) the one whose terms are largest in
    total: the label combination and rate pattern the frame is nearest to."""
    return max(
        rules,
        key=lambda r: (r.strength, sum(t for t in r.terms if t is not None), -r.number),
    )


# ---------------------------------------------------------------------- words
def _labels_range(library: GestureLibrary, joint: str, labels: Sequence[str]) -> str:
    sets = {mf.name: mf for v in library.inputs if v.name == joint for mf in v.mfs}
    spans = sorted(_support(sets[lbl]) for lbl in labels)
    merged: list[list[float]] = []
    for lo, hi in spans:
        if merged and lo <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], hi)
        else:
            merged.append([lo, hi])
    return ", ".join(f"{lo:.0f}–{hi:.0f}" for lo, hi in merged)


def describe_gesture(library: GestureLibrary, name: str) -> list[str]:
    """The gesture in words: a title line, then its posture (joint: labels and their
    range in counts) and, for a manipulation, its motion."""
    g = library.gesture(name)
    title = f"{name} ({g.kind}{', drives ' + g.motion.dof if g.motion else ''})"
    lines = [f"{title}: {g.description}" if g.description else title]
    posture = [
        f"{j} {'|'.join(g.posture[j])} ({_labels_range(library, j, g.posture[j])})"
        for j in ANGLE_INPUTS
        if j in g.posture
    ]
    if posture:
        lines.append("  posture: " + ", ".join(posture) + "; other joints free")
    if g.motion is not None:
        m = g.motion
        ref = m.rates[0]
        rate_var = library.inputs[len(ANGLE_INPUTS)]
        feet = [abs(v) for mf in rate_var.mfs for v in _support(mf)]
        parts = [f"{ref} ({JOINT_WORDS.get(ref, ref)})"] + [
            f"{j} ({JOINT_WORDS.get(j, j)}) "
            + ("the same way" if m.direction(j) == m.direction(ref) else "the opposite way")
            for j in m.rates[1:]
        ]
        lines.append(
            f"  motion: move {', '.join(parts)}, either direction, "
            f"{min(feet):g}–{max(feet):g} counts/s"
        )
        others = [j for j, _ in m.joints if j not in m.rates]
        if others:
            lines.append(f"  (also moving, not tested: {', '.join(others)})")
    return lines


def render(advice: GestureAdvice, *, t: float | None = None) -> str:
    """Fixed-width text of one advice (no colour): the header, one line per posture joint
    and tested rate, the closest rule and the confusable gestures."""
    a = advice
    head = f"target {a.target}"
    if a.state is not None:
        head += f" in {a.state}" + ("" if a.admissible else " (not admissible there!)")
    if t is not None:
        head += f"   t {t:7.2f} s"
    verdict = "YES" if a.achieved else "no"
    lines = [
        head,
        f"recognised: {a.recognised or 'none'}   target reached: {verdict}   "
        f"closeness {a.strength:.2f}   posture {a.posture:.2f}",
        f"{'input':<8}{'now':>6}  {'needs':<7}{'range':<10}{'µ':>5}  hint",
    ]
    for j in a.joints:
        rng = f"{j.support[0]:.0f}–{j.support[1]:.0f}"
        lines.append(
            f"{j.joint:<8}{j.value:>6.0f}  {j.label:<7}{rng:<10}{j.membership:>5.2f}  {j.hint()}"
        )
    for r in a.rates:
        need = "still" if r.sign == 0 else ("raise" if r.sign > 0 else "lower")
        rng = f"{r.low:g}–{r.high:g}/s"
        lines.append(
            f"{'D_' + r.joint:<8}{r.rate:>6.0f}  {need:<7}{rng:<10}{r.membership:>5.2f}  {r.hint()}"
        )
    rule = a.rule
    lines.append(
        f"rules: {a.rules_fired} of {a.rules_total} fire; closest #{rule.number} at "
        f"{rule.strength:.2f}, limited by {rule.limiting} ({rule.limiting_degree:.2f})"
    )
    if a.firing:
        others = ", ".join(f"{n} {s:.2f}" for n, s in a.firing.items())
        lines.append(f"also firing: {others}")
    else:
        lines.append("also firing: none")
    return "\n".join(lines)


# ---------------------------------------------------------------------- practice
@dataclass(frozen=True)
class Task:
    """One gesture to practise.

    Attributes:
        gesture: the target.
        state: the master state it is recognised in (None: every gesture).
        time_limit: seconds before the practice moves on without it; None: no limit.
    """

    gesture: str
    state: str | None
    time_limit: float | None = None


@dataclass(frozen=True)
class TaskResult:
    """How one task went.

    Attributes:
        task: the task.
        start: glove time of its first frame, s.
        seconds: how long it ran, s.
        frames: its frames.
        held: frames on which the target was recognised.
        achieved_after: seconds from its start until it was achieved, or None.
        worst: input -> how often it was the one most in the way, over the advice
            samples taken while the target was not recognised.
    """

    task: Task
    start: float
    seconds: float
    frames: int
    held: int
    achieved_after: float | None
    worst: Mapping[str, int] = field(hash=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "worst", MappingProxyType(dict(self.worst)))

    @property
    def held_fraction(self) -> float:
        """Share of its frames with the target recognised."""
        return self.held / self.frames if self.frames else 0.0


class Practice:
    """Tasks one after the other over a stream of frames (pure: the caller feeds frames).

    A task is achieved when the target has been recognised for ``hold`` seconds: without
    a break for a static gesture, in total for a manipulation (it is recognised only
    while the joints move, stroke by stroke). With ``advance`` the practice then moves
    on to the next task, as it does when a task's time limit runs out; without it, the
    one task runs until the frames end.

    Args:
        coach: the coach (its recogniser recognises each frame).
        tasks: what to practise, in order (at least one).
        rate: frame rate, Hz (``hold`` is counted in frames).
        hold: seconds the target must be recognised.
        advance: move on once a task is achieved.
    """

    def __init__(
        self,
        coach: Coach,
        tasks: Sequence[Task],
        *,
        rate: float,
        hold: float = 0.5,
        advance: bool = True,
    ) -> None:
        if not tasks:
            raise ValueError("nothing to practise: no tasks")
        for task in tasks:
            check_gesture(coach.library, task.gesture)
        self.coach = coach
        self.tasks = tuple(tasks)
        self.hold_frames = max(1, math.ceil(hold * rate - 1e-9))
        self.advance = advance
        self.results: list[TaskResult] = []
        self._index = 0
        self._last: Recognition | None = None
        self._reset(None)

    def _reset(self, start: float | None) -> None:
        self._start = start
        self._t = start
        self._frames = 0
        self._held = 0
        self._run = 0  # recognised frames counting towards the hold
        self._achieved: float | None = None
        self._worst: dict[str, int] = {}

    @property
    def done(self) -> bool:
        """Every task has run."""
        return self._index >= len(self.tasks)

    @property
    def index(self) -> int:
        """0-based index of the current task."""
        return self._index

    @property
    def task(self) -> Task:
        """The current task."""
        return self.tasks[min(self._index, len(self.tasks) - 1)]

    @property
    def elapsed(self) -> float:
        """Seconds the current task has run."""
        return 0.0 if self._start is None or self._t is None else self._t - self._start

    @property
    def achieved_after(self) -> float | None:
        """When the current task was achieved (s after its start), or None."""
        return self._achieved

    def push(self, t: float, features: ArrayLike) -> Recognition | None:
        """One frame at glove time ``t``: recognise it for the current task and move on
        when the task is achieved (with ``advance``) or out of time. Returns the
        recognition (None once every task has run)."""
        if self.done:
            return None
        task = self.task
        if self._start is None:
            self._start = t
        self._t = t
        x = np.asarray(features, dtype=np.float64)
        rec = self.coach.recognizer.step(x, task.state)
        self._last = rec
        self._frames += 1
        hit = rec.candidate == task.gesture
        static = self.coach.library.gestures[task.gesture].is_static
        if hit:
            self._held += 1
            self._run += 1
        elif static:
            self._run = 0
        if self._achieved is None and self._run >= self.hold_frames:
            self._achieved = t - self._start
        if (self._achieved is not None and self.advance) or (
            task.time_limit is not None and t - self._start >= task.time_limit
        ):
            self._finish()
        return rec

    def advise(self, features: ArrayLike) -> GestureAdvice:
        """The advice for the current task on the frame last pushed (its features); a
        sample for the summary's most frequent offending input."""
        task = self.task
        advice = self.coach.advise(task.gesture, features, task.state, self._last)
        if not advice.achieved and advice.worst is not None and not self.done:
            self._worst[advice.worst] = self._worst.get(advice.worst, 0) + 1
        return advice

    def finish(self) -> list[TaskResult]:
        """End the practice (the frames ran out): closes the current task; returns the
        results of every task that ran."""
        if not self.done and self._frames:
            self._finish()
        return list(self.results)

    def _finish(self) -> None:
        assert self._start is not None and self._t is not None
        self.results.append(
            TaskResult(
                task=self.task,
                start=self._start,
                seconds=self._t - self._start,
                frames=self._frames,
                held=self._held,
                achieved_after=self._achieved,
                worst=self._worst,
            )
        )
        self._index += 1
        self._last = None
        self._reset(None)


def summary_lines(results: Sequence[TaskResult], total: int | None = None) -> list[str]:
    """The end-of-practice summary: one line per gesture (tasks of the same gesture
    together), then a total line. ``total``: how many tasks there were (to report the
    ones never reached)."""
    per: dict[str, list[TaskResult]] = {}
    for r in results:
        per.setdefault(r.task.gesture, []).append(r)
    w = max([len("gesture"), *(len(g) for g in per)])
    lines = [
        f"{'gesture':<{w}}  {'achieved':>8}  {'time to achieve':>15}  {'held':>5}  "
        "most often in the way"
    ]
    for gesture, rs in per.items():
        ok = [r.achieved_after for r in rs if r.achieved_after is not None]
        frames = sum(r.frames for r in rs)
        held = sum(r.held for r in rs) / frames if frames else 0.0
        worst: dict[str, int] = {}
        for r in rs:
            for k, v in r.worst.items():
                worst[k] = worst.get(k, 0) + v
        way = _most(worst)
        tta = f"{sum(ok) / len(ok):.2f} s" if ok else "-"
        lines.append(f"{gesture:<{w}}  {f'{len(ok)}/{len(rs)}':>8}  {tta:>15}  {held:>5.0%}  {way}")
    for i, r in enumerate(results, start=1):
        if r.achieved_after is None and len(results) > 1:
            lines.append(
                f"not achieved: step {i} {r.task.gesture} ({r.seconds:.1f} s): {_most(r.worst)}"
            )
    done = sum(1 for r in results if r.achieved_after is not None)
    line = f"achieved {done} of {len(results)} tasks"
    if total is not None and total > len(results):
        line += f" ({total - len(results)} not reached)"
    lines.append(line)
    return lines


def _most(worst: Mapping[str, int]) -> str:
    """``"TProx (88% of 35 samples)"``: the most frequent offending input (first on ties)."""
    samples = sum(worst.values())
    if not samples:
        return "-"
    name = max(worst, key=lambda k: (worst[k], -list(worst).index(k)))
    return f"{name} ({worst[name] / samples:.0%} of {samples} samples)"
