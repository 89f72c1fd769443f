"""The gesture library as values: gestures, motions, the library and the FIS built from it.

A :class:`GestureLibrary` holds the 22 FIS inputs and their membership functions, the
output variable, and every :class:`Gesture`: name, output code, kind, the master states
in which it is admissible, its posture (per joint: the labels it accepts; a joint left out
is don't care) and, for a manipulation, its :class:`Motion`. The library generates its
rules and its :class:`~handyman.core.fuzzy.FIS` (per master state, cached).

Libraries are built by :func:`handyman.core.gestures.tomlfile.loads_library`, which
checks the invariants listed in :mod:`handyman.core.gestures`; the values here are frozen.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Literal

from ...errors import LibraryError
from ..features import ANGLE_INPUTS
from ..fuzzy.system import FIS, MembershipFunction, Rule, Variable
from ..vocabulary import DOFS, KINDS, MASTER_STATES

__all__ = [
    "DOFS",
    "KINDS",
    "MASTER_STATES",
    "MOTION_JOINTS",
    "OUTPUT_POINTS",
    "Gesture",
    "GestureLibrary",
    "Motion",
]

#: Joints a motion may name: the ten angle joints and the two wrist sensors (rates only).
MOTION_JOINTS: tuple[str, ...] = (*ANGLE_INPUTS, "P2", "P3")
#: Output grid of MATLAB's Mamdani defuzzification; codes must lie on it.
OUTPUT_POINTS = 101
#: Membership function types a library may use: piecewise linear, so overlaps are exact.
PIECEWISE_LINEAR = ("trimf", "trapmf")


@dataclass(frozen=True)
class Motion:
    """What moves during a manipulation gesture.

    Attributes:
        joints: (joint, direction) pairs: the joints that move, each a name from
            :data:`MOTION_JOINTS`, with direction +1 or -1 in raw counts relative to the
            others (the whole pattern may run either way).
        dof: the task DoF the gesture drives (one of :data:`DOFS`).
        measured_on: the joint whose displacement is the DoF's displacement.
        rates: the joints whose rates the fuzzy rules test (a subset of ``joints``).
    """

    joints: tuple[tuple[str, int], ...]
    dof: str
    measured_on: str
    rates: tuple[str, ...]

    def direction(self, joint: str) -> int:
        """The relative direction (+1/-1) of a moving joint."""
        for name, sign in self.joints:
            if name == joint:
                return sign
        raise KeyError(f"{joint!r} does not move in {self.dof}")


@dataclass(frozen=True)
class Gesture:
    """One gesture of the library.

    Attributes:
        name: unique name, also its output set's label.
        code: the FIS output code (Table 3.3, ours for the grasps).
        kind: ``"standby"``, ``"formation"``, ``"grasp"`` or ``"manipulation"``.
        admissible: master states in which the recogniser may report it.
        posture: joint -> accepted labels (any of them; the first is the prototype's);
            joints not present are don't care. Read-only.
        motion: for a manipulation, what moves; None for a static gesture.
        description: one line for people.
        source: where in the thesis the gesture comes from.
        prototype_overrides: prototype values for don't-care joints, replacing the
            library's neutral values.
        still: joints (:data:`MOTION_JOINTS`) whose rate must be still (the library's
            still rate set) for the gesture to fire.
    """

    name: str
    code: int
    kind: Literal["standby", "formation", "grasp", "manipulation"]
    admissible: tuple[str, ...]
    posture: Mapping[str, tuple[str, ...]] = field(hash=False)
    motion: Motion | None = None
    description: str = ""
    source: str = ""
    prototype_overrides: Mapping[str, float] = field(default_factory=dict, hash=False)
    still: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "posture", MappingProxyType(dict(self.posture)))
        object.__setattr__(
            self, "prototype_overrides", MappingProxyType(dict(self.prototype_overrides))
        )

    @property
    def is_static(self) -> bool:
        """True for standby, formation and grasp gestures (no motion)."""
        return self.motion is None

    def admissible_in(self, state: str | None) -> bool:
        """Whether the gesture may be reported in master ``state`` (None: any state)."""
        return state is None or state in self.admissible


@dataclass(frozen=True)
class GestureLibrary:
    """A loaded gesture library. Build one with :func:`load_library`.

    Attributes:
        name: the library's name (the FIS name).
        inputs: the 22 FIS input variables, in :data:`FEATURE_NAMES` order.
        output: the output variable: one triangle per gesture, at its code.
        gestures: name -> :class:`Gesture`, in file order.
        neutral: joint -> comfortable raw count for don't-care joints.
        description: one line from the file.
        source: the file the library came from.
    """

    name: str
    inputs: tuple[Variable, ...]
    output: Variable
    gestures: Mapping[str, Gesture] = field(hash=False)
    neutral: Mapping[str, float] = field(hash=False)
    description: str = ""
    source: str = "<string>"
    _fis_cache: dict[str | None, FIS] = field(
        default_factory=dict, init=False, repr=False, compare=False, hash=False
    )
    _rules_cache: dict[str, tuple[Rule, ...]] = field(
        default_factory=dict, init=False, repr=False, compare=False, hash=False
    )

    def __post_init__(self) -> None:
        object.__setattr__(self, "gestures", MappingProxyType(dict(self.gestures)))
        object.__setattr__(self, "neutral", MappingProxyType(dict(self.neutral)))

    # ------------------------------------------------------------------ queries
    @property
    def names(self) -> tuple[str, ...]:
        """Gesture names in file order (the order of the output sets)."""
        return tuple(self.gestures)

    @property
    def rate_range(self) -> tuple[float, float]:
        """The rate inputs' range in counts/s."""
        return self.inputs[len(ANGLE_INPUTS)].range

    @property
    def no_gesture_output(self) -> float:
        """The crisp output when no rule fires: MATLAB's mid-range (the thesis's 520)."""
        lo, hi = self.output.range
        return (lo + hi) / 2.0

    def gesture(self, name: str) -> Gesture:
        """The gesture ``name``.

        Raises:
            LibraryError: the library has no such gesture; the message lists its names.
        """
        if name not in self.gestures:
            raise LibraryError(
                f"no gesture {name!r} (gestures: {', '.join(self.names)})", source=self.source
            )
        return self.gestures[name]

    def gesture_for_code(self, code: float) -> Gesture | None:
        """The gesture whose code is ``code`` (an integer value), or None."""
        for g in self.gestures.values():
            if g.code == code:
                return g
        return None

    def admissible(self, state: str | None) -> tuple[str, ...]:
        """Names of the gestures admissible in master ``state`` (None: all)."""
        if state is not None and state not in MASTER_STATES:
            raise ValueError(f"unknown master state {state!r} (known: {', '.join(MASTER_STATES)})")
        return tuple(n for n, g in self.gestures.items() if g.admissible_in(state))

    def prototype(self, name: str) -> dict[str, float]:
        """Target raw counts of the ten angle joints for gesture ``name``, nominal subject.

        A constrained joint gets the peak (core centre) of its first accepted label; a
        don't-care joint the gesture's override or the library's neutral value.
        """
        g = self.gestures[name]
        sets = {v.name: {mf.name: mf for mf in v.mfs} for v in self.inputs}
        out: dict[str, float] = {}
        for joint in ANGLE_INPUTS:
            labels = g.posture.get(joint)
            if labels:
                out[joint] = _core_centre(sets[joint][labels[0]])
            else:
                out[joint] = float(g.prototype_overrides.get(joint, self.neutral[joint]))
        return out

    # ------------------------------------------------------------------ FIS
    def rules_for(self, name: str) -> tuple[Rule, ...]:
        """The AND rules of gesture ``name``: its posture's label product times its rate
        patterns (one rule per combination of accepted labels and rate sets)."""
        rules = self._rules_cache.get(name)
        if rules is None:
            g = self.gestures[name]
            rules = tuple(_expand(g, self.inputs, 1 + self.names.index(name)))
            self._rules_cache[name] = rules
        return rules

    def fis(self, state: str | None = None) -> FIS:
        """The generated FIS; with ``state``, only the rules of gestures admissible there.

        Every variant has the same inputs and output (all output sets), so set indices
        and codes do not depend on the state.
        """
        cached = self._fis_cache.get(state)
        if cached is not None:
            return cached
        rules = [r for n in self.admissible(state) for r in self.rules_for(n)]
        fis = FIS(name=self.name, inputs=self.inputs, outputs=(self.output,), rules=tuple(rules))
        self._fis_cache[state] = fis
        return fis


def _core_centre(mf: MembershipFunction) -> float:
    p = mf.params
    return float(p[1]) if mf.type == "trimf" else float(p[1] + p[2]) / 2.0


def _expand(g: Gesture, inputs: Sequence[Variable], consequent: int) -> Iterator[Rule]:
    index = {v.name: i for i, v in enumerate(inputs)}
    joints = [j for j in ANGLE_INPUTS if j in g.posture]
    choices = [[inputs[index[j]].mf_index(lbl) for lbl in g.posture[j]] for j in joints]
    rate_var = inputs[len(ANGLE_INPUTS)]
    fixed = {index[f"D_{j}"]: _still_index(rate_var) for j in g.still}
    rate_patterns: list[dict[int, int]] = [{}]
    if g.motion is not None:
        pos = [k for k, mf in enumerate(rate_var.mfs, 1) if _core_centre(mf) > 0]
        neg = [k for k, mf in enumerate(rate_var.mfs, 1) if _core_centre(mf) < 0]
        rate_patterns = []
        for sign in (1, -1):
            cols = [index[f"D_{j}"] for j in g.motion.rates]
            groups = [pos if sign * g.motion.direction(j) > 0 else neg for j in g.motion.rates]
            for combo in itertools.product(*groups):
                rate_patterns.append(dict(zip(cols, combo, strict=True)))
    for labels in itertools.product(*choices):
        for rates in rate_patterns:
            ante = [0] * len(inputs)
            for j, code in zip(joints, labels, strict=True):
                ante[index[j]] = code
            for col, code in (*rates.items(), *fixed.items()):
                ante[col] = code
            yield Rule(tuple(ante), (consequent,), 1.0, 1)


def _still_index(rate_var: Variable) -> int:
    """1-based index of the still rate set (the one covering 0); 0 if there is none."""
    for k, mf in enumerate(rate_var.mfs, 1):
        if mf.params[0] <= 0 <= mf.params[-1] and _core_centre(mf) == 0:
            return k
    return 0
