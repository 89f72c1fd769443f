"""Gesture library TOML: text in, library out (:func:`loads_library`) and back
(:func:`dumps_library`); no files (reading them is :mod:`handyman.edges.library`'s).

The reader validates as it builds: every error is a :class:`~handyman.errors.LibraryError`
naming the source, the line and the dotted field (``gestures.XR.posture.TBase``). The
writer gives text the reader turns back into an equal library.
"""

from __future__ import annotations

import itertools
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from ...errors import FisFormatError, LibraryError
from ..features import ANGLE_INPUTS, FEATURE_NAMES, RATE_INPUTS
from ..fuzzy.system import MembershipFunction, Variable
from ..tomltext import parse_toml
from .model import (
    DOFS,
    KINDS,
    MASTER_STATES,
    MOTION_JOINTS,
    OUTPUT_POINTS,
    PIECEWISE_LINEAR,
    Gesture,
    GestureLibrary,
    Motion,
    _core_centre,
    _still_index,
)
from .uniqueness import set_overlap

__all__ = ["dumps_library", "field_line", "loads_library"]

_LABEL = re.compile(r"^[A-Za-z0-9_.+-]+$")  # valid as a .fis label and in Octave's reader


# ====================================================================== reading
def loads_library(text: str, source: str = "<string>") -> GestureLibrary:
    """Parse a gesture library from TOML ``text``; ``source`` names it in errors and
    becomes the library's :attr:`~GestureLibrary.source`.

    Raises:
        LibraryError: the text is not valid TOML or breaks the schema; the message names
            ``source``, the line and the field.
    """
    doc = parse_toml(text, source=source, error=LibraryError)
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
            if mf_type not in PIECEWISE_LINEAR:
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


# ====================================================================== writing
def _toml_str(s: str) -> str:
    out = ['"']
    for ch in s:
        code = ord(ch)
        if ch in '"\\':
            out.append("\\" + ch)
        elif ch == "\n":
            out.append("\\n")
        elif ch == "\t":
            out.append("\\t")
        elif code < 0x20 or code == 0x7F:
            out.append(f"\\u{code:04X}")
        else:
            out.append(ch)
    out.append('"')
    return "".join(out)


def _toml_key(s: str) -> str:
    bare = s and all(c.isascii() and (c.isalnum() or c in "_-") for c in s)
    return s if bare else _toml_str(s)


def _toml_num(x: float) -> str:
    return repr(float(x))


def _toml_array(xs: Sequence[float]) -> str:
    return "[" + ", ".join(_toml_num(x) for x in xs) + "]"


def _labels(lbls: Sequence[str]) -> str:
    if len(lbls) == 1:
        return _toml_str(lbls[0])
    return "[" + ", ".join(_toml_str(x) for x in lbls) + "]"


def dumps_library(lib: GestureLibrary, *, header: Sequence[str] = ()) -> str:
    """A library as TOML text that :func:`loads_library` reads back to an equal library
    (every field but ``source``; floats keep every bit).

    Args:
        lib: the library (a user library from :func:`handyman.apps.calibration.calibrate`,
            or any loaded one).
        header: comment lines written first (without ``#``).
    """
    angles = lib.inputs[: len(ANGLE_INPUTS)]
    rates = lib.inputs[len(ANGLE_INPUTS) :]
    out = [f"# {line}".rstrip() for line in header]
    if out:
        out.append("")
    out += [
        "[library]",
        f"name = {_toml_str(lib.name)}",
        f"description = {_toml_str(lib.description)}",
        f"output = {_toml_str(lib.output.name)}",
        f"output_range = {_toml_array(lib.output.range)}",
        f"output_halfwidth = {_toml_num(_halfwidth(lib))}",
        "",
        "[angles]",
        f"range = {_toml_array(angles[0].range)}",
        "",
        "[angles.sets]",
    ]
    for v in angles:
        sets = ", ".join(f"{_toml_key(mf.name)} = {_toml_array(mf.params)}" for mf in v.mfs)
        out.append(f"{_toml_key(v.name)} = {{ {sets} }}")
    out += ["", "[angles.neutral]"]
    out += [f"{_toml_key(j)} = {_toml_num(lib.neutral[j])}" for j in ANGLE_INPUTS]
    out += [
        "",
        "[rates]",
        "inputs = [" + ", ".join(_toml_str(v.name) for v in rates) + "]",
        f"range = {_toml_array(rates[0].range)}",
        "",
        "[rates.sets]",
    ]
    out += [f"{_toml_key(mf.name)} = {_toml_array(mf.params)}" for mf in rates[0].mfs]
    for g in lib.gestures.values():
        key = f"gestures.{_toml_key(g.name)}"
        out += [
            "",
            f"[{key}]",
            f"code = {g.code}",
            f"kind = {_toml_str(g.kind)}",
            f"description = {_toml_str(g.description)}",
            f"source = {_toml_str(g.source)}",
            "admissible = [" + ", ".join(_toml_str(s) for s in g.admissible) + "]",
        ]
        if g.still:
            out.append("still = [" + ", ".join(_toml_str(j) for j in g.still) + "]")
        if g.posture:
            out += ["", f"[{key}.posture]"]
            out += [f"{_toml_key(j)} = {_labels(lbls)}" for j, lbls in g.posture.items()]
        if g.motion is not None:
            m = g.motion
            joints = ", ".join(f"[{_toml_str(j)}, {d}]" for j, d in m.joints)
            out += [
                "",
                f"[{key}.motion]",
                f"joints = [{joints}]",
                "rates = [" + ", ".join(_toml_str(j) for j in m.rates) + "]",
                f"dof = {_toml_str(m.dof)}",
                f"measured_on = {_toml_str(m.measured_on)}",
            ]
        if g.prototype_overrides:
            out += ["", f"[{key}.prototype]"]
            out += [f"{_toml_key(j)} = {_toml_num(v)}" for j, v in g.prototype_overrides.items()]
    return "\n".join(out) + "\n"


def _halfwidth(lib: GestureLibrary) -> float:
    p = lib.output.mfs[0].params
    return float(p[1] - p[0])


def field_line(text: str, path: str) -> int | None:
    """The line of a dotted field path (``gestures.XR.posture.TBase``) in library TOML
    ``text``, found as :func:`loads_library`'s own messages find it; None if not found.

    For checks made after loading (a calibrated library against its base library) that
    must name the line like the loader does.
    """
    return _Builder(text, "<string>").line_of(path)
