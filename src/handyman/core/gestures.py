"""The gesture library: gestures as data, the FIS generated from them, and a uniqueness proof.

A library is one TOML file (the shipped one is ``data/gestures/handyman.toml``). It defines
the 22 FIS inputs and their membership functions, the output variable, and every gesture:
name, output code, kind, the master states in which it is admissible, its posture (per
joint: the labels it accepts; a joint left out is don't care) and, for a manipulation, its
motion (the joints that move and their relative directions, the rates its rules test, the
task DoF it drives and the joint its displacement is measured on).

This module is pure: it reads the TOML text, builds frozen values and a
:class:`~handyman.core.fuzzy.FIS`, and computes overlaps from the membership functions.
It does not evaluate frames (that is :mod:`handyman.core.recognizers.fuzzy`) and knows
nothing about the master state machine beyond the state names.

Invariants (checked when a library is loaded):

* the inputs are :data:`handyman.core.features.FEATURE_NAMES`, in that order, so a feature
  matrix from :func:`handyman.core.features.compute_features` is a FIS input matrix;
* every set is a ``trimf`` or ``trapmf`` (piecewise linear, so overlaps are exact);
* at most one rate set covers 0, the **still** set: it peaks at 0 and overlaps no other
  rate set, so "still" and "moving" never fire together; manipulation rules test only
  the moving sets (a still joint fires none of them, so a manipulation needs motion), and
  a gesture's ``still`` joints test the still set;
* every output code lies on the 101-point output grid and the output triangles do not
  overlap, so a lone firing set defuzzifies to exactly its code.
"""

from __future__ import annotations

import functools
import itertools
import math
import os
import re
import tomllib
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from os import PathLike, fspath
from types import MappingProxyType
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from ..errors import FisFormatError, LibraryError
from .features import ANGLE_INPUTS, FEATURE_NAMES, RATE_INPUTS
from .fuzzy.system import FIS, MembershipFunction, Rule, Variable

__all__ = [
    "DEFAULT_THRESHOLD",
    "DOFS",
    "KINDS",
    "MASTER_STATES",
    "MOTION_JOINTS",
    "OUTPUT_POINTS",
    "Gesture",
    "GestureLibrary",
    "Motion",
    "OverlapReport",
    "Witness",
    "check_uniqueness",
    "default_library_path",
    "field_line",
    "load_library",
    "loads_library",
    "overlap_point",
    "set_overlap",
    "witness_frame",
]

#: Master states of the TaskMan master state machine (``standby`` is also the five-finger
#: formation). A gesture's ``admissible`` names some of these.
MASTER_STATES: tuple[str, ...] = (
    "standby",
    "formation2",
    "formation3",
    "grasp2",
    "grasp3",
    "grasp5",
    "grasp_pistol",
    "manipulation2",
    "manipulation3",
    "manipulation5",
    "manipulation_pistol",
)
KINDS: tuple[str, ...] = ("standby", "formation", "grasp", "manipulation")
#: Task degrees of freedom a manipulation gesture can drive (Table 3.3 order, then PG).
DOFS: tuple[str, ...] = ("XR", "XT", "YR", "YT", "ZR", "ZT", "PG")
#: Joints a motion may name: the ten angle joints and the two wrist sensors (rates only).
MOTION_JOINTS: tuple[str, ...] = (*ANGLE_INPUTS, "P2", "P3")
#: Output grid of MATLAB's Mamdani defuzzification; codes must lie on it.
OUTPUT_POINTS = 101
#: Default of ``handyman gestures check``: the largest joint firing strength two gestures
#: admissible in one state may reach. Neighbouring Table 3.2 sets cross at up to 0.128
#: (PBase "5"/"45"), gestures that share a label reach 1.
DEFAULT_THRESHOLD = 0.15

Array = NDArray[np.float64]
_LABEL = re.compile(r"^[A-Za-z0-9_.+-]+$")  # valid as a .fis label and in Octave's reader
_PIECEWISE_LINEAR = ("trimf", "trapmf")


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


# ====================================================================== loading
def default_library_path() -> str:
    """Path of the shipped library, ``handyman/data/gestures/handyman.toml``."""
    return str(resources.files("handyman") / "data" / "gestures" / "handyman.toml")


def load_library(path: str | PathLike[str] | None = None) -> GestureLibrary:
    """Load a gesture library from a TOML file (default: the shipped library).

    Loading the same unchanged file again returns the same (immutable) library, so the
    FIS and engines it has built are reused.

    Raises:
        LibraryError: the file is not valid TOML or breaks the schema; the message names
            the file, the line and the field.
    """
    p = default_library_path() if path is None else fspath(path)
    st = os.stat(p)
    return _load_cached(os.path.realpath(p), p, st.st_mtime_ns, st.st_size)


@functools.lru_cache(maxsize=16)
def _load_cached(real: str, shown: str, mtime_ns: int, size: int) -> GestureLibrary:
    return loads_library(LibraryError.read_text(real, source=shown), source=shown)


def loads_library(text: str, source: str = "<string>") -> GestureLibrary:
    """Parse a gesture library from TOML text; see :func:`load_library`."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        m = re.search(r"\(at line (\d+), column (\d+)\)", str(exc))
        msg = re.sub(r"\s*\(at line \d+, column \d+\)", "", str(exc))
        raise LibraryError(
            f"invalid TOML: {msg}",
            source=source,
            line=int(m.group(1)) if m else None,
            column=int(m.group(2)) if m else None,
        ) from None
    return _Builder(text, source).build(doc)


class _Builder:
    """Validates a parsed TOML document and builds the library, locating errors by line."""

    def __init__(self, text: str, source: str) -> None:
        self.source = source
        self.lines = text.split("\n")  # TOML's newline; str.splitlines breaks at more
        self.headers: dict[str, int] = {}
        for i, line in enumerate(self.lines, 1):
            m = re.match(r"\s*\[\s*([^\[\]]+?)\s*\]\s*(#.*)?$", line)
            if m:
                self.headers[re.sub(r"\s+", "", m.group(1)).replace('"', "")] = i

    # ---------------------------------------------------------------- errors
    def line_of(self, path: str) -> int | None:
        """Best line for a dotted field path such as ``gestures.XR.posture.TBase``."""
        parts = path.split(".")
        for cut in range(len(parts), 0, -1):
            table = ".".join(parts[:cut])
            if table in self.headers:
                start = self.headers[table]
                rest = parts[cut:]
                if not rest:
                    return start
                return self._find_key(start, rest) or start
        return None

    def _find_key(self, header: int, keys: list[str]) -> int | None:
        """1-based line of ``keys`` (a key, then keys inside its inline table) below the
        table header on line ``header``; None if the first key is not in that table."""
        idx = header  # 0-based index of the line after the header
        found: int | None = None
        for key in keys:
            pat = re.compile(rf'(^|[{{,\s])"?{re.escape(key)}"?\s*=')
            for i in range(idx, len(self.lines)):
                if i > idx and re.match(r"\s*\[", self.lines[i]):
                    break  # the next table
                if pat.search(self.lines[i]):
                    found, idx = i + 1, i  # a nested key may sit on the same line
                    break
            else:
                break
        return found

    def error(self, path: str, problem: str) -> LibraryError:
        return LibraryError(
            f"{path}: {problem}" if path else problem,
            source=self.source,
            line=self.line_of(path) if path else None,
        )

    # ---------------------------------------------------------------- helpers
    def table(
        self, obj: Any, path: str, allowed: Iterable[str], required: Iterable[str] = ()
    ) -> dict[str, Any]:
        if not isinstance(obj, dict):
            raise self.error(path, f"expected a table, got {_kind(obj)}")
        allowed = tuple(allowed)
        for key in obj:
            if key not in allowed:
                raise self.error(
                    f"{path}.{key}" if path else key,
                    f"unknown field (expected one of: {', '.join(allowed)})",
                )
        for key in required:
            if key not in obj:
                raise self.error(path, f"missing {'field' if path else 'table'} {key!r}")
        return obj

    def number(self, obj: Any, path: str) -> float:
        if isinstance(obj, bool) or not isinstance(obj, int | float):
            raise self.error(path, f"expected a number, got {_kind(obj)}")
        try:
            value = float(obj)  # a TOML integer may be too large for a float
        except OverflowError:
            value = math.inf
        if not math.isfinite(value):
            raise self.error(path, "must be finite")
        return value

    def numbers(self, obj: Any, path: str, n: int | None = None) -> tuple[float, ...]:
        if not isinstance(obj, list):
            raise self.error(path, f"expected an array of numbers, got {_kind(obj)}")
        if n is not None and len(obj) != n:
            raise self.error(path, f"expected {n} numbers, got {len(obj)}")
        return tuple(self.number(v, path) for v in obj)

    def string(self, obj: Any, path: str) -> str:
        if not isinstance(obj, str):
            raise self.error(path, f"expected a string, got {_kind(obj)}")
        return obj

    def label(self, obj: Any, path: str) -> str:
        s = self.string(obj, path)
        if not _LABEL.match(s):
            raise self.error(path, f"{s!r} is not a valid name (letters, digits and _ . + - only)")
        return s

    def strings(self, obj: Any, path: str) -> tuple[str, ...]:
        if isinstance(obj, str):
            return (obj,)
        if not isinstance(obj, list) or not obj:
            raise self.error(path, f"expected a string or a non-empty array, got {_kind(obj)}")
        out = tuple(self.string(v, path) for v in obj)
        dup = sorted({s for s in out if out.count(s) > 1})
        if dup:
            raise self.error(path, f"listed twice: {', '.join(dup)}")
        return out

    def range_(self, obj: Any, path: str) -> tuple[float, float]:
        lo, hi = self.numbers(obj, path, 2)
        if not lo < hi:
            raise self.error(path, f"range must be [lo, hi] with lo < hi, got [{lo:g}, {hi:g}]")
        return lo, hi

    def sets(self, obj: Any, path: str) -> tuple[MembershipFunction, ...]:
        if not isinstance(obj, dict) or not obj:
            raise self.error(path, f"expected a table of label = [params], got {_kind(obj)}")
        mfs = []
        for lbl, params in obj.items():
            where = f"{path}.{lbl}"
            name = self.label(lbl, where)
            if isinstance(params, dict):
                self.table(params, where, ("type", "params"), ("type", "params"))
                mf_type = self.string(params["type"], f"{where}.type")
                values = self.numbers(params["params"], f"{where}.params")
            else:
                values = self.numbers(params, where)
                if len(values) not in (3, 4):
                    raise self.error(
                        where,
                        f"expected [a, b, c] (trimf) or [a, b, c, d] (trapmf), "
                        f"got {len(values)} numbers",
                    )
                mf_type = "trimf" if len(values) == 3 else "trapmf"
            if mf_type not in _PIECEWISE_LINEAR:
                raise self.error(where, f"type must be trimf or trapmf, got {mf_type!r}")
            try:
                mfs.append(MembershipFunction(name, mf_type, values))
            except FisFormatError as exc:
                raise self.error(where, exc.problem) from None
        return tuple(mfs)

    # ---------------------------------------------------------------- build
    def build(self, doc: dict[str, Any]) -> GestureLibrary:
        self.table(
            doc,
            "",
            ("library", "angles", "rates", "gestures"),
            ("library", "angles", "rates", "gestures"),
        )
        lib = self.table(
            doc["library"],
            "library",
            ("name", "description", "output", "output_range", "output_halfwidth"),
            ("name", "output", "output_range", "output_halfwidth"),
        )
        name = self.label(lib["name"], "library.name")
        out_name = self.label(lib["output"], "library.output")
        out_range = self.range_(lib["output_range"], "library.output_range")
        halfwidth = self.number(lib["output_halfwidth"], "library.output_halfwidth")
        if halfwidth <= 0:
            raise self.error("library.output_halfwidth", "must be positive")

        inputs, neutral = self.build_angles(doc["angles"])
        inputs += self.build_rates(doc["rates"])
        gtab = doc["gestures"]
        if not isinstance(gtab, dict) or not gtab:
            raise self.error("gestures", "expected at least one [gestures.NAME] table")
        sets = {v.name: v for v in inputs}
        gestures = {g: self.build_gesture(g, body, sets) for g, body in gtab.items()}
        output = self.build_output(out_name, out_range, halfwidth, gestures)
        if out_name in FEATURE_NAMES:
            raise self.error("library.output", f"{out_name!r} is also an input name")
        return GestureLibrary(
            name=name,
            inputs=tuple(inputs),
            output=output,
            gestures=gestures,
            neutral=neutral,
            description=self.string(lib.get("description", ""), "library.description"),
            source=self.source,
        )

    def build_angles(self, obj: Any) -> tuple[list[Variable], dict[str, float]]:
        t = self.table(obj, "angles", ("range", "sets", "neutral"), ("range", "sets", "neutral"))
        rng = self.range_(t["range"], "angles.range")
        sets = self.table(t["sets"], "angles.sets", ANGLE_INPUTS, ANGLE_INPUTS)
        if tuple(sets) != ANGLE_INPUTS:
            raise self.error(
                "angles.sets",
                f"joints must be listed in FIS input order: {', '.join(ANGLE_INPUTS)}",
            )
        inputs = [Variable(j, rng, self.sets(sets[j], f"angles.sets.{j}")) for j in ANGLE_INPUTS]
        ntab = self.table(t["neutral"], "angles.neutral", ANGLE_INPUTS, ANGLE_INPUTS)
        neutral = {}
        for j in ANGLE_INPUTS:
            v = self.number(ntab[j], f"angles.neutral.{j}")
            if not rng[0] <= v <= rng[1]:
                raise self.error(f"angles.neutral.{j}", f"{v:g} lies outside angles.range")
            neutral[j] = v
        return inputs, neutral

    def build_rates(self, obj: Any) -> list[Variable]:
        t = self.table(obj, "rates", ("inputs", "range", "sets"), ("inputs", "range", "sets"))
        names = self.strings(t["inputs"], "rates.inputs")
        if names != RATE_INPUTS:
            raise self.error("rates.inputs", f"must be exactly: {', '.join(RATE_INPUTS)}")
        rng = self.range_(t["range"], "rates.range")
        mfs = self.sets(t["sets"], "rates.sets")
        still = [mf for mf in mfs if mf.params[0] < 0 < mf.params[-1]]
        for mf in mfs:
            lo, hi = mf.params[0], mf.params[-1]
            if lo == 0 and hi == 0:
                raise self.error(f"rates.sets.{mf.name}", "a rate set needs a non-empty support")
        if len(still) > 1:
            raise self.error(
                f"rates.sets.{still[1].name}",
                f"only one rate set may cover 0 (the still set), {still[0].name} already does",
            )
        for mf in still:
            where = f"rates.sets.{mf.name}"
            if _core_centre(mf) != 0:
                raise self.error(where, "the still set (covering 0) must peak at 0")
            for other in mfs:
                if other is not mf and set_overlap(mf, other) > 0:
                    raise self.error(
                        where,
                        f"the still set must not overlap a moving set ({other.name}): "
                        "still and moving would fire together",
                    )
        if not any(_core_centre(m) > 0 for m in mfs) or not any(_core_centre(m) < 0 for m in mfs):
            raise self.error("rates.sets", "needs at least one positive and one negative set")
        return [Variable(n, rng, mfs) for n in names]

    def build_gesture(self, name: str, obj: Any, inputs: Mapping[str, Variable]) -> Gesture:
        path = f"gestures.{name}"
        self.label(name, path)
        t = self.table(
            obj,
            path,
            (
                "code",
                "kind",
                "admissible",
                "posture",
                "motion",
                "description",
                "source",
                "prototype",
                "still",
            ),
            ("code", "kind", "admissible"),
        )
        code = t["code"]
        if isinstance(code, bool) or not isinstance(code, int):
            raise self.error(f"{path}.code", f"expected an integer, got {_kind(code)}")
        kind = self.string(t["kind"], f"{path}.kind")
        if kind not in KINDS:
            raise self.error(f"{path}.kind", f"{kind!r} is not one of: {', '.join(KINDS)}")
        admissible = self.strings(t["admissible"], f"{path}.admissible")
        for s in admissible:
            if s not in MASTER_STATES:
                raise self.error(
                    f"{path}.admissible",
                    f"unknown master state {s!r} (known: {', '.join(MASTER_STATES)})",
                )
        posture: dict[str, tuple[str, ...]] = {}
        ptab = self.table(t.get("posture", {}), f"{path}.posture", ANGLE_INPUTS)
        for joint, labels in ptab.items():
            where = f"{path}.posture.{joint}"
            lbls = self.strings(labels, where)
            known = [mf.name for mf in inputs[joint].mfs]
            for lbl in lbls:
                if lbl not in known:
                    raise self.error(where, f"unknown label {lbl!r} (labels: {', '.join(known)})")
            posture[joint] = lbls
        motion = None
        if "motion" in t:
            if kind != "manipulation":
                raise self.error(f"{path}.motion", f"only manipulation gestures move, not {kind}")
            motion = self.build_motion(t["motion"], f"{path}.motion")
        elif kind == "manipulation":
            raise self.error(path, "a manipulation gesture needs a [motion] table")
        if not posture and motion is None:
            raise self.error(path, "a static gesture needs at least one posture joint")
        still: tuple[str, ...] = ()
        if "still" in t:
            still = self.strings(t["still"], f"{path}.still")
            rate_var = inputs[RATE_INPUTS[0]]
            if not _still_index(rate_var):
                raise self.error(f"{path}.still", "the library has no still rate set (covering 0)")
            for j in still:
                if j not in MOTION_JOINTS:
                    raise self.error(
                        f"{path}.still", f"unknown joint {j!r} (known: {', '.join(MOTION_JOINTS)})"
                    )
                if motion is not None and any(j == m for m, _ in motion.joints):
                    raise self.error(f"{path}.still", f"{j} moves in this gesture")
        overrides = {}
        otab = self.table(t.get("prototype", {}), f"{path}.prototype", ANGLE_INPUTS)
        for joint, value in otab.items():
            where = f"{path}.prototype.{joint}"
            if joint in posture:
                raise self.error(where, "overrides are for don't-care joints; this one is set")
            overrides[joint] = self.number(value, where)
        return Gesture(
            name=name,
            code=code,
            kind=kind,  # type: ignore[arg-type]  # checked against KINDS above
            admissible=tuple(s for s in MASTER_STATES if s in admissible),
            posture=posture,
            motion=motion,
            description=self.string(t.get("description", ""), f"{path}.description"),
            source=self.string(t.get("source", ""), f"{path}.source"),
            prototype_overrides=overrides,
            still=still,
        )

    def build_motion(self, obj: Any, path: str) -> Motion:
        t = self.table(
            obj, path, ("joints", "rates", "dof", "measured_on"), ("joints", "dof", "measured_on")
        )
        raw = t["joints"]
        if not isinstance(raw, list) or not raw:
            raise self.error(f"{path}.joints", "expected a non-empty array of [joint, +1|-1]")
        joints: list[tuple[str, int]] = []
        for item in raw:
            if (
                not isinstance(item, list)
                or len(item) != 2
                or not isinstance(item[0], str)
                or item[1] not in (1, -1)
                or isinstance(item[1], bool)
            ):
                raise self.error(
                    f"{path}.joints", f"expected [joint, 1] or [joint, -1], got {item!r}"
                )
            if item[0] not in MOTION_JOINTS:
                raise self.error(
                    f"{path}.joints",
                    f"unknown joint {item[0]!r} (known: {', '.join(MOTION_JOINTS)})",
                )
            if any(j == item[0] for j, _ in joints):
                raise self.error(f"{path}.joints", f"{item[0]} listed twice")
            joints.append((item[0], int(item[1])))
        moving = [j for j, _ in joints]
        rates = self.strings(t.get("rates", moving), f"{path}.rates")
        for j in rates:
            if j not in moving:
                raise self.error(f"{path}.rates", f"{j!r} is not one of the moving joints")
        dof = self.string(t["dof"], f"{path}.dof")
        if dof not in DOFS:
            raise self.error(f"{path}.dof", f"{dof!r} is not one of: {', '.join(DOFS)}")
        measured = self.string(t["measured_on"], f"{path}.measured_on")
        if measured not in moving:
            raise self.error(f"{path}.measured_on", f"{measured!r} is not one of the moving joints")
        return Motion(tuple(joints), dof, measured, rates)

    def build_output(
        self, name: str, rng: tuple[float, float], halfwidth: float, gestures: Mapping[str, Gesture]
    ) -> Variable:
        lo, hi = rng
        step = (hi - lo) / (OUTPUT_POINTS - 1)
        mid = (lo + hi) / 2.0
        seen: dict[int, str] = {}
        dofs: dict[str, str] = {}
        for g in gestures.values():
            where = f"gestures.{g.name}.code"
            if g.code in seen:
                raise self.error(where, f"code {g.code} is already used by {seen[g.code]}")
            seen[g.code] = g.name
            if not lo + halfwidth <= g.code <= hi - halfwidth:
                raise self.error(where, f"code {g.code}'s set must lie inside output_range")
            if abs((g.code - lo) / step - round((g.code - lo) / step)) > 1e-9:
                raise self.error(
                    where, f"code {g.code} is not on the {OUTPUT_POINTS}-point output grid"
                )
            if abs(g.code - mid) < halfwidth + step:
                raise self.error(
                    where, f"code {g.code} is too close to the no-gesture value {mid:g}"
                )
            if g.motion is not None:
                if g.motion.dof in dofs:
                    raise self.error(
                        f"gestures.{g.name}.motion.dof",
                        f"DoF {g.motion.dof} is already driven by {dofs[g.motion.dof]}",
                    )
                dofs[g.motion.dof] = g.name
        codes = sorted(seen)
        for a, b in itertools.pairwise(codes):
            if b - a < 2 * halfwidth:
                raise self.error(
                    f"gestures.{seen[b]}.code",
                    f"codes {a} and {b} are closer than two output half-widths "
                    f"({2 * halfwidth:g}): their sets would overlap",
                )
        mfs = tuple(
            MembershipFunction(g.name, "trimf", (g.code - halfwidth, g.code, g.code + halfwidth))
            for g in gestures.values()
        )
        return Variable(name, rng, mfs)


def _kind(obj: Any) -> str:
    if isinstance(obj, bool):
        return "a boolean"
    if isinstance(obj, int | float):
        return f"the number {obj!r}"
    if isinstance(obj, str):
        return f"the string {obj!r}"
    if isinstance(obj, list):
        return "an array"
    if isinstance(obj, dict):
        return "a table"
    return type(obj).__name__


# ====================================================================== uniqueness
def _breakpoints(mf: MembershipFunction) -> Array:
    """The sorted distinct breakpoints of a trimf/trapmf set (its support's ends among
    them)."""
    return np.unique(np.asarray(mf.params, dtype=np.float64))


def set_overlap(a: MembershipFunction, b: MembershipFunction) -> float:
    """``max_x min(mu_a(x), mu_b(x))``, exactly, for two trimf/trapmf sets.

    Both sets are piecewise linear and continuous on their closed supports (a MATLAB
    shoulder jumps only at the support's edge), so on the supports' intersection
    ``min(mu_a, mu_b)`` is piecewise linear and concave between breakpoints: the maximum
    is at a breakpoint of either set or where the two cross between breakpoints.
    """
    return overlap_point(a, b)[1]


def overlap_point(a: MembershipFunction, b: MembershipFunction) -> tuple[float, float]:
    """``(x, value)``: where ``min(mu_a, mu_b)`` is largest, and that value (see
    :func:`set_overlap`). For disjoint sets the value is 0 and ``x`` a support edge."""
    for mf in (a, b):
        if mf.type not in _PIECEWISE_LINEAR:
            raise ValueError(f"exact overlap needs trimf/trapmf, got {mf.type}")
    ax, bx = _breakpoints(a), _breakpoints(b)
    lo, hi = max(ax[0], bx[0]), min(ax[-1], bx[-1])
    if lo > hi:
        return float(lo), 0.0

    # Degrees from the sets themselves (MATLAB's formulas, ratios of differences): an
    # interpolation through the knots divides by the knots' spacing, which overflows when
    # two knots are a subnormal distance apart.
    inner = [k[(k > lo) & (k < hi)] for k in (ax, bx)]
    pts = np.unique(np.concatenate([[lo, hi], *inner]))
    d = a(pts) - b(pts)
    cand = [pts]
    if len(pts) > 1:
        d0, d1 = d[:-1], d[1:]
        cross = (d0 * d1) < 0
        t = d0[cross] / (d0[cross] - d1[cross])
        cand.append(pts[:-1][cross] + t * (pts[1:][cross] - pts[:-1][cross]))
    x = np.concatenate(cand)
    both = np.minimum(a(x), b(x))
    k = int(np.argmax(both))
    return float(x[k]), float(both[k])


def _overlap_tables(inputs: Sequence[Variable]) -> list[Array]:
    """Per input, (k+1, k+1) table of set overlaps; index 0 is don't care (overlap = the
    other set's height, 1 for these normal sets)."""
    tables = []
    for v in inputs:
        k = len(v.mfs)
        t = np.ones((k + 1, k + 1))
        for i, j in itertools.product(range(k), repeat=2):
            t[i + 1, j + 1] = set_overlap(v.mfs[i], v.mfs[j])
        tables.append(t)
    return tables


@dataclass(frozen=True)
class Witness:
    """Where two gestures come closest to firing together.

    Attributes:
        input: the input that limits the best rule pair: where the two are told apart.
        value: the pair's overlap (the best rule pair's joint strength).
        rules: indices of the two rules in :meth:`GestureLibrary.rules_for` of each gesture.
    """

    input: str
    value: float
    rules: tuple[int, int]


@dataclass(frozen=True)
class OverlapReport:
    """Result of :func:`check_uniqueness`.

    Attributes:
        names: gesture names, the order of the matrix rows and columns.
        matrix: (g, g) largest strength with which both gestures of a pair can fire on one
            frame (1 on the diagonal).
        shared: (g, g) True where the two gestures are admissible in a common state.
        threshold: the largest value a shared pair may reach.
        witness: for each pair (a, b), a before b in ``names``, with a positive value.
    """

    names: tuple[str, ...]
    matrix: Array
    shared: NDArray[np.bool_]
    threshold: float
    witness: Mapping[tuple[str, str], Witness] = field(hash=False)

    def value(self, a: str, b: str) -> float:
        """The overlap of gestures ``a`` and ``b``."""
        return float(self.matrix[self.names.index(a), self.names.index(b)])

    @property
    def violations(self) -> list[tuple[str, str, float]]:
        """Pairs admissible in a common state whose overlap exceeds the threshold."""
        out = []
        for i, j in itertools.combinations(range(len(self.names)), 2):
            if self.shared[i, j] and self.matrix[i, j] > self.threshold:
                out.append((self.names[i], self.names[j], float(self.matrix[i, j])))
        return out

    @property
    def ok(self) -> bool:
        """True when no shared pair exceeds the threshold."""
        return not self.violations

    def worst(self, *, shared_only: bool = True) -> tuple[str, str] | None:
        """The pair with the largest overlap (sharing a state, unless ``shared_only`` is
        False), or None when every such pair is disjoint."""
        best: tuple[float, str, str] | None = None
        for (a, b), w in self.witness.items():
            if shared_only and not self.shared[self.names.index(a), self.names.index(b)]:
                continue
            if best is None or w.value > best[0]:
                best = (w.value, a, b)
        return None if best is None else (best[1], best[2])

    def max_shared(self) -> float:
        """Largest overlap among pairs admissible in a common state (0 if none)."""
        off = self.shared & ~np.eye(len(self.names), dtype=bool)
        return float(self.matrix[off].max()) if off.any() else 0.0

    def max_any(self) -> float:
        """Largest overlap among all pairs, shared state or not."""
        off = ~np.eye(len(self.names), dtype=bool)
        return float(self.matrix[off].max()) if off.any() else 0.0


def check_uniqueness(lib: GestureLibrary, threshold: float = DEFAULT_THRESHOLD) -> OverlapReport:
    """For every pair of gestures, the largest strength with which both can fire on one frame.

    Rules are AND (min) over inputs treated as independent, so for rules r, s the largest
    common strength is ``min_i max_x min(mu_ri(x), mu_si(x))`` (a don't-care term is 1),
    and a pair's value is its maximum over rule pairs. The per-set overlap is exact
    (:func:`set_overlap`). Treating the inputs as independent can only over-estimate, so
    a pair under the threshold is proven to stay under it on every frame; the bound is
    attained by :func:`witness_frame`.
    """
    names = lib.names
    tables = _overlap_tables(lib.inputs)
    codes = {n: _codes(lib, n) for n in names}
    g = len(names)
    matrix = np.eye(g)
    witness: dict[tuple[str, str], Witness] = {}
    for i, j in itertools.combinations(range(g), 2):
        a, b = codes[names[i]], codes[names[j]]  # (ra, 22), (rb, 22)
        per_input = np.stack(
            [tables[k][a[:, k][:, None], b[:, k][None, :]] for k in range(len(tables))]
        )  # (22, ra, rb)
        joint = per_input.min(axis=0)  # (ra, rb)
        ra, rb = np.unravel_index(int(np.argmax(joint)), joint.shape)
        value = float(joint[ra, rb])
        matrix[i, j] = matrix[j, i] = value
        if value > 0:
            k = int(np.argmin(per_input[:, ra, rb]))
            witness[(names[i], names[j])] = Witness(lib.inputs[k].name, value, (int(ra), int(rb)))
    shared = np.array(
        [
            [bool(set(lib.gestures[p].admissible) & set(lib.gestures[q].admissible)) for q in names]
            for p in names
        ]
    )
    return OverlapReport(names, matrix, shared, float(threshold), witness)


def _codes(lib: GestureLibrary, name: str) -> NDArray[np.intp]:
    return np.array([r.antecedent for r in lib.rules_for(name)], dtype=np.intp)


def witness_frame(lib: GestureLibrary, report: OverlapReport, a: str, b: str) -> Array:
    """A (22,) feature frame on which gestures ``a`` and ``b`` both fire with the strength
    ``report`` gives for the pair: the bound is attained, not just an upper limit.

    Each input takes the point where the best rule pair's two sets overlap most (the peak
    of the one set when the other rule does not care; the neutral value, or rate 0, when
    neither does).

    Raises:
        ValueError: the two gestures cannot fire together (overlap 0).
    """
    key = (a, b) if (a, b) in report.witness else (b, a)
    if key not in report.witness:
        raise ValueError(f"{a} and {b} cannot fire on the same frame")
    w = report.witness[key]
    ra = lib.rules_for(key[0])[w.rules[0]].antecedent
    rb = lib.rules_for(key[1])[w.rules[1]].antecedent
    x = np.zeros(len(lib.inputs))
    for k, (var, ca, cb) in enumerate(zip(lib.inputs, ra, rb, strict=True)):
        if ca and cb:
            x[k] = overlap_point(var.mfs[ca - 1], var.mfs[cb - 1])[0]
        elif ca or cb:
            x[k] = _core_centre(var.mfs[max(ca, cb) - 1])
        elif var.name in lib.neutral:
            x[k] = lib.neutral[var.name]
    return x


def field_line(text: str, path: str) -> int | None:
    """The line of a dotted field path (``gestures.XR.posture.TBase``) in library TOML
    ``text``, found as :func:`loads_library`'s own messages find it; None if not found.

    For checks made after loading (a calibrated library against its base library) that
    must name the line like the loader does.
    """
    return _Builder(text, "<string>").line_of(path)
