"""The coach: one frame's features against a target gesture (:class:`Coach`), and which
gesture a practice state expects.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ...core.features import ANGLE_INPUTS, FEATURE_NAMES
from ...core.fuzzy.system import FIS
from ...core.recognizers.fuzzy import FuzzyRecognizer
from .advice import GestureAdvice, JointAdvice, RateAdvice, RuleAdvice
from .sets import _core, _distance, _goal, _peak, _support

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ...core.fuzzy.engine import Engine, Explanation, RuleTrace
    from ...core.fuzzy.system import MembershipFunction
    from ...core.gestures import Gesture, GestureLibrary
    from ...core.recognizers.fuzzy import Recognition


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
    from ..evaluation.expected import gesture_expected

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


def _closest(rules: Sequence[RuleTrace]) -> RuleTrace:
    """The strongest rule; among equals (all 0, say) the one whose terms are largest in
    total: the label combination and rate pattern the frame is nearest to."""
    return max(
        rules,
        key=lambda r: (r.strength, sum(t for t in r.terms if t is not None), -r.number),
    )
