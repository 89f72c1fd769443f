"""Read and write MATLAB ``.fis`` text files.

The reader accepts both layouts MATLAB has written: the current one (R2018b+ ``writeFIS``,
with ``Version=2.0``) and the older one without a ``Version`` line, together with the quirks
found in real files and other readers (``docs/fis-format.md``): parameters padded to four
numbers, ``%`` comments (whole-line and trailing) and ``#`` comment lines, blanks around
``=`` and before the rule comma, empty method names, numbers with few decimals, rule codes
written as floats (``1.000``), and the stale ``Enabled``/``LockRange``/``LockValid`` keys of
old fuzzylite exports (skipped with a :class:`~handyman.errors.FisFormatWarning`). Where
MATLAB accepts what a strict reading would not, so does the reader, with a warning when
the file relies on it: a variable's MF lines are read by position, as MATLAB does, so a
repeated or misnumbered ``MFk=`` key is only a warning; a file that is not UTF-8 is read
as Windows-1252 (what MATLAB on Windows writes), with a warning; an input and an output
may share a name (rules refer to variables by index).

Warnings are :class:`~handyman.errors.FisFormatWarning`, issued through :mod:`warnings`
with the text ``FILE:LINE: ...``; the command line prints each as one line on stderr.

Every problem raises :class:`~handyman.errors.FisFormatError` naming the source, the line
and what is wrong. The model's own validation (:mod:`handyman.core.fuzzy.system`) has no line
numbers, so its errors are re-raised here with the line of the offending MF, rule or key.

The writer emits ``Version=2.0``, MATLAB's key order, integer rule codes and the shortest
decimal that round-trips each float (``repr``), so read → write → read gives an equal
:class:`~handyman.core.fuzzy.system.FIS` and write → read → write is byte-identical. It refuses
names that MATLAB's reader cannot read back (empty, quotes, ``%``, control characters and
the separators ``= : , [ ]``), and writes names with blanks, which MATLAB reads, with a
warning that GNU Octave's reader cannot.

This module reads text and builds values; it does not evaluate anything.
"""

from __future__ import annotations

import math
import os
import re
import warnings
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Literal

from ...errors import FisFormatError, FisFormatWarning
from .membership import PARAM_COUNTS
from .system import (
    AGG_METHODS,
    AND_METHODS,
    DEFUZZ_METHODS,
    FIS,
    IMP_METHODS,
    OR_METHODS,
    MembershipFunction,
    Rule,
    Variable,
)

__all__ = ["decode_fis", "dumps_fis", "load_fis", "loads_fis", "save_fis"]

_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_COUNT = re.compile(r"\d+")
_SECTION = re.compile(r"\[\s*([A-Za-z]+)\s*(\d*)\s*\]")
_KEY = re.compile(r"[A-Za-z][A-Za-z0-9]*")
_QUOTED = re.compile(r"'([^']*)'")
_MF_VALUE = re.compile(r"'([^']*)'\s*:\s*'([^']*)'\s*,\s*(\[.*\])")
_MF_KEY = re.compile(r"MF(\d+)")
_BINARY = re.compile(r"[\x00-\x08\x0b-\x1f\x7f]")
_RULE_PUNCTUATION = str.maketrans(",():", "    ")
# Characters that break MATLAB's reader (% starts a comment, quotes end the name, the MF
# line splits on =:,[]) or any text file (control characters). Blanks MATLAB reads;
# Octave 0.4.6 does not (it reads names with sscanf %s), so they draw a warning.
_UNWRITABLE = re.compile(r"['\"%=:,\[\]\x00-\x1f\x7f\x85\u2028\u2029]|[^\S ]")
_BLANK = re.compile(r"\s")

_MAX_PADDED = 4  # legacy fis.c stores up to MF_PARA_N = 4 parameters per MF
_STALE_KEYS = ("Enabled", "LockRange", "LockValid")  # old fuzzylite exports; MATLAB rejects
_SYSTEM_KEYS = (
    "Name",
    "Type",
    "Version",
    "NumInputs",
    "NumOutputs",
    "NumRules",
    "AndMethod",
    "OrMethod",
    "ImpMethod",
    "AggMethod",
    "DefuzzMethod",
)
_VARIABLE_KEYS = ("Name", "Range", "NumMFs")
_METHOD_LEGAL = {
    "AndMethod": AND_METHODS,
    "OrMethod": OR_METHODS,
    "ImpMethod": IMP_METHODS,
    "AggMethod": AGG_METHODS,
}
_METHOD_KEYS = {
    "AndMethod": "and_method",
    "OrMethod": "or_method",
    "ImpMethod": "imp_method",
    "AggMethod": "agg_method",
    "DefuzzMethod": "defuzz_method",
}
# Where a model error (no line number) points, by the start of its message.
_RULE_ERROR = re.compile(r"rule (\d+):")
_MF_ERROR = re.compile(r"(input|output) '(.*?)' MF '(.*?)':")
_KEY_ERROR = re.compile(r"(Type|AndMethod|OrMethod|ImpMethod|AggMethod|DefuzzMethod)\b")


@dataclass
class _Section:
    """One ``[Header]`` and the meaningful (comment-free, stripped) lines under it."""

    kind: str  # "System", "Input", "Output" or "Rules"
    index: int  # 1-based number of an Input/Output section, 0 otherwise
    line: int
    body: list[tuple[int, str]] = field(default_factory=list)

    @property
    def title(self) -> str:
        return f"[{self.kind}{self.index or ''}]"


class _Reader:
    """Parses one text; holds the source name and the line of every element for errors."""

    def __init__(self, source: str) -> None:
        self.source = source
        self.key_lines: dict[str, int] = {}
        self.mf_lines: dict[tuple[str, str, str], int] = {}
        self.name_lines: list[tuple[str, int]] = []
        self.rule_lines: list[int] = []

    def warn(self, problem: str, line: int | None) -> None:
        where = self.source if line is None else f"{self.source}:{line}"
        warnings.warn(f"{where}: {problem}", FisFormatWarning, stacklevel=3)

    def error(self, problem: str, line: int | None) -> FisFormatError:
        return FisFormatError(problem, source=self.source, line=line)

    # ------------------------------------------------------------------ lines, sections
    def lines(self, text: str) -> Iterator[tuple[int, str]]:
        """(line number, content) of every line that is not blank or a comment."""
        text = text.removeprefix("\ufeff").replace("\r\n", "\n").replace("\r", "\n")
        for number, raw in enumerate(text.split("\n"), start=1):
            if _BINARY.search(raw):
                raise self.error("binary data (control characters): not a .fis text file", number)
            content = _strip_comment(raw).strip()
            if content and not content.startswith("#"):
                yield number, content

    def sections(self, text: str) -> dict[tuple[str, int], _Section]:
        found: dict[tuple[str, int], _Section] = {}
        current: _Section | None = None
        for number, content in self.lines(text):
            header = _SECTION.fullmatch(content)
            if header is None:
                if current is None:
                    raise self.error(
                        f"expected the [System] section header, got {_clip(content)!r}: "
                        "this is not a .fis file",
                        number,
                    )
                current.body.append((number, content))
                continue
            kind, digits = header.groups()
            if kind not in ("System", "Input", "Output", "Rules") or (
                bool(digits) != (kind in ("Input", "Output"))
            ):
                raise self.error(
                    f"unknown section {content!r} (expected [System], [Input<k>], "
                    "[Output<k>] or [Rules])",
                    number,
                )
            index = int(digits) if digits else 0
            if kind in ("Input", "Output") and index == 0:
                raise self.error(f"section {content!r}: numbering starts at 1", number)
            if current is None and kind != "System":
                raise self.error(f"the file must start with [System], not {content!r}", number)
            if (kind, index) in found:
                first = found[(kind, index)].line
                raise self.error(f"duplicate section {content!r} (first at line {first})", number)
            current = found[(kind, index)] = _Section(kind, index, number)
        if not found:
            raise self.error("empty file: no [System] section, this is not a .fis file", None)
        return found

    def keys(
        self, section: _Section, allowed: tuple[str, ...]
    ) -> tuple[dict[str, tuple[str, int]], list[tuple[str, str, int]]]:
        """``Key=value`` pairs of a System/Input/Output section, {key: (value, line)}, and
        its ``MFk=`` lines in file order, [(key, value, line)]."""
        pairs: dict[str, tuple[str, int]] = {}
        mf_lines: list[tuple[str, str, int]] = []
        for number, content in section.body:
            key, eq, value = content.partition("=")
            key = key.strip()
            if not eq or not _KEY.fullmatch(key):
                raise self.error(
                    f"{section.title}: expected Key=value, got {_clip(content)!r}", number
                )
            if key in _STALE_KEYS:
                self.warn(
                    f"ignoring the key {key!r} (written by old fuzzylite exports, not part "
                    "of the MATLAB format)",
                    number,
                )
                continue
            if key not in allowed and not (section.kind != "System" and _MF_KEY.fullmatch(key)):
                raise self.error(
                    f"{section.title}: unknown key {key!r} (expected {', '.join(allowed)}"
                    + ("" if section.kind == "System" else ", MF<k>")
                    + ")",
                    number,
                )
            if _MF_KEY.fullmatch(key) and section.kind != "System":
                mf_lines.append((key, value.strip(), number))  # read by position
                continue
            if key in pairs:
                raise self.error(
                    f"{section.title}: duplicate key {key!r} (first at line {pairs[key][1]})",
                    number,
                )
            pairs[key] = (value.strip(), number)
        return pairs, mf_lines

    def require(
        self, pairs: dict[str, tuple[str, int]], key: str, section: _Section
    ) -> tuple[str, int]:
        try:
            return pairs[key]
        except KeyError:
            raise self.error(f"{section.title} has no {key}= line", section.line) from None

    # ------------------------------------------------------------------ values
    def quoted(self, value: str, line: int, key: str) -> str:
        m = _QUOTED.fullmatch(value)
        if m is None:
            raise self.error(f"{key} must be a quoted string like {key}='...', got {value!r}", line)
        return m.group(1)

    def number(self, token: str, line: int, what: str) -> float:
        if not _NUMBER.fullmatch(token):
            raise self.error(f"{what}: {_clip(token)!r} is not a number", line)
        x = float(token)
        if not math.isfinite(x):
            raise self.error(f"{what}: {_clip(token)!r} is out of the floating-point range", line)
        return x

    def count(self, value: str, line: int, key: str) -> int:
        if not _COUNT.fullmatch(value):
            raise self.error(f"{key} must be a non-negative integer, got {_clip(value)!r}", line)
        return int(value)

    def vector(self, value: str, line: int, what: str) -> list[float]:
        if not (value.startswith("[") and value.endswith("]")):
            raise self.error(f"{what} must be a list like [1 2 3], got {_clip(value)!r}", line)
        tokens = value[1:-1].replace(",", " ").split()
        return [self.number(t, line, what) for t in tokens]

    # ------------------------------------------------------------------ structure
    def system(self, text: str) -> FIS:
        found = self.sections(text)
        sys_section = found[("System", 0)]
        pairs, _ = self.keys(sys_section, _SYSTEM_KEYS)
        self.key_lines = {key: line for key, (_, line) in pairs.items()}
        self.key_lines["[System]"] = sys_section.line

        def get(key: str) -> tuple[str, int]:
            return self.require(pairs, key, sys_section)

        name = self.quoted(*get("Name"), "Name")
        fis_type = self.quoted(*get("Type"), "Type")
        version = ""
        if "Version" in pairs:
            version = pairs["Version"][0].strip("'")
        n_in = self.count(*get("NumInputs"), "NumInputs")
        n_out = self.count(*get("NumOutputs"), "NumOutputs")
        n_rules = self.count(*get("NumRules"), "NumRules")
        methods = {attr: self.quoted(*get(key), key) for key, attr in _METHOD_KEYS.items()}
        self.check_system(fis_type, methods)

        inputs = self.variables(found, "Input", n_in, n_in)
        outputs = self.variables(found, "Output", n_out, n_in)
        if ("Rules", 0) not in found:
            raise self.error(
                f"NumRules={n_rules} but there is no [Rules] section", self.key_lines["NumRules"]
            )
        rules = self.rules(found[("Rules", 0)], n_in, n_out, n_rules)
        try:
            return FIS(
                name=name,
                inputs=tuple(inputs),
                outputs=tuple(outputs),
                rules=tuple(rules),
                type=fis_type,  # type: ignore[arg-type]  # validated by FIS
                version=version,
                **methods,
            )
        except FisFormatError as exc:
            raise self.error(exc.problem, self.locate(exc.problem)) from None

    def check_system(self, fis_type: str, methods: dict[str, str]) -> None:
        """The [System] keys on their own, before any variable: a wrong Type or method
        is the most fundamental problem of a file, reported first. (An empty method is
        legal unless a rule needs it; the model checks that once the rules are read.)"""
        if fis_type not in DEFUZZ_METHODS:
            raise self.error(
                f"Type must be 'mamdani' or 'sugeno', got {fis_type!r}", self.key_lines["Type"]
            )
        for key, legal in _METHOD_LEGAL.items():
            value = methods[_METHOD_KEYS[key]]
            if value and value not in legal:
                raise self.error(
                    f"{key} {value!r} is not supported (valid: {', '.join(legal)})",
                    self.key_lines[key],
                )
        defuzz, legal = methods["defuzz_method"], DEFUZZ_METHODS[fis_type]
        if defuzz not in legal:
            raise self.error(
                f"DefuzzMethod {defuzz!r} is not valid for a {fis_type} FIS "
                f"(valid: {', '.join(legal)})",
                self.key_lines["DefuzzMethod"],
            )

    def variables(
        self, found: dict[tuple[str, int], _Section], kind: str, n: int, n_inputs: int
    ) -> list[Variable]:
        count_key = f"Num{kind}s"
        extra = sorted(i for k, i in found if k == kind and i > n)
        if extra:
            section = found[(kind, extra[0])]
            raise self.error(
                f"{section.title} found but {count_key}={n} (line {self.key_lines[count_key]})",
                section.line,
            )
        out = []
        for index in range(1, n + 1):
            if (kind, index) not in found:
                raise self.error(
                    f"{count_key}={n} but there is no [{kind}{index}] section",
                    self.key_lines[count_key],
                )
            out.append(self.variable(found[(kind, index)], n_inputs))
        return out

    def variable(self, section: _Section, n_inputs: int) -> Variable:
        pairs, mf_lines = self.keys(section, _VARIABLE_KEYS)
        kind = section.kind.lower()
        name_value, name_line = self.require(pairs, "Name", section)
        name = self.quoted(name_value, name_line, "Name")
        self.name_lines.append((f"{kind} {name!r}", name_line))
        range_value, range_line = self.require(pairs, "Range", section)
        bounds = self.vector(range_value, range_line, "Range")
        if len(bounds) != 2:
            raise self.error(f"Range must be [lo hi], got {len(bounds)} numbers", range_line)
        try:
            Variable(name, (bounds[0], bounds[1]))
        except FisFormatError as exc:
            raise self.error(exc.problem, range_line if name else name_line) from None
        n_mfs_line = self.require(pairs, "NumMFs", section)[1]
        n_mfs = self.count(*self.require(pairs, "NumMFs", section), "NumMFs")
        # MATLAB reads a variable's NumMFs MF lines by position and ignores the number in
        # the key (a MathWorks demo writes MF2= twice); so does this reader, with a warning
        # where the number is not the position.
        if len(mf_lines) > n_mfs:
            key, _, line = mf_lines[n_mfs]
            raise self.error(
                f"{section.title}: {key} is MF line {n_mfs + 1} but NumMFs={n_mfs} "
                f"(line {n_mfs_line})",
                line,
            )
        if len(mf_lines) < n_mfs:
            raise self.error(
                f"{section.title}: NumMFs={n_mfs} but there is no MF{len(mf_lines) + 1}= line",
                n_mfs_line,
            )
        mfs: list[MembershipFunction] = []
        for position, (key, value, line) in enumerate(mf_lines, start=1):
            if key != f"MF{position}":
                self.warn(
                    f"{section.title}: {key} is MF line {position}; read as MF{position}, by "
                    "position, as MATLAB does",
                    line,
                )
            mf = self.membership(value, line, f"{kind} {name!r}", n_inputs)
            if any(m.name == mf.name for m in mfs):
                raise self.error(f"{kind} {name!r}: duplicate MF name {mf.name!r}", line)
            self.mf_lines[(kind, name, mf.name)] = line
            mfs.append(mf)
        return Variable(name, (bounds[0], bounds[1]), tuple(mfs))

    def membership(self, value: str, line: int, owner: str, n_inputs: int) -> MembershipFunction:
        m = _MF_VALUE.fullmatch(value)
        if m is None:
            raise self.error(
                f"{owner}: expected MFk='label':'type',[params], got {_clip(value)!r}", line
            )
        label, mf_type, vector = m.groups()
        params = self.vector(vector, line, f"{owner}: MF {label!r} parameters")
        if mf_type in ("constant", "linear"):
            want = 1 if mf_type == "constant" else n_inputs + 1
            if len(params) != want:
                raise self.error(
                    f"{owner}: MF {label!r}: {mf_type} takes {want} parameters here "
                    f"({'one' if mf_type == 'constant' else 'one per input plus a constant'}), "
                    f"got {len(params)}",
                    line,
                )
        elif mf_type in PARAM_COUNTS:
            want = PARAM_COUNTS[mf_type]
            if not want <= len(params) <= max(want, _MAX_PADDED):
                raise self.error(
                    f"{owner}: MF {label!r}: {mf_type} takes {want} parameters, got {len(params)}"
                    + (" (old files pad to 4, never more)" if len(params) > _MAX_PADDED else ""),
                    line,
                )
            if any(params[want:]):
                self.warn(
                    f"{owner}: MF {label!r}: {mf_type} takes {want} parameters; ignoring "
                    f"the non-zero padding {params[want:]}",
                    line,
                )
            params = params[:want]
        try:
            return MembershipFunction(label, mf_type, tuple(params))
        except FisFormatError as exc:
            raise self.error(f"{owner}: {exc.problem}", line) from None

    def rules(self, section: _Section, n_in: int, n_out: int, n_rules: int) -> list[Rule]:
        rules: list[Rule] = []
        want = n_in + n_out + 2
        for number, content in section.body:
            if len(rules) == n_rules:
                raise self.error(
                    f"NumRules={n_rules} (line {self.key_lines['NumRules']}) but this is "
                    f"rule {n_rules + 1}",
                    number,
                )
            tokens = content.translate(_RULE_PUNCTUATION).split()
            if len(tokens) != want:
                raise self.error(
                    f"rule {len(rules) + 1}: expected {want} numbers ({n_in} antecedent and "
                    f"{n_out} consequent codes, weight, connection), got {len(tokens)}",
                    number,
                )
            values = [self.number(t, number, f"rule {len(rules) + 1}") for t in tokens]
            codes = [self.code(v, number) for v in values[:-2]]
            if values[-1] not in (1.0, 2.0):
                raise self.error(
                    f"rule connection must be 1 (AND) or 2 (OR), got {tokens[-1]}", number
                )
            connection: Literal[1, 2] = 1 if values[-1] == 1.0 else 2
            try:
                rules.append(Rule(tuple(codes[:n_in]), tuple(codes[n_in:]), values[-2], connection))
            except FisFormatError as exc:
                raise self.error(exc.problem, number) from None
            self.rule_lines.append(number)
        if len(rules) < n_rules:
            raise self.error(
                f"NumRules={n_rules} but the [Rules] section (line {section.line}) has "
                f"{len(rules)} rule{'s' if len(rules) != 1 else ''}",
                self.key_lines["NumRules"],
            )
        return rules

    def code(self, value: float, line: int) -> int:
        whole = math.trunc(value)
        if value != whole:
            raise self.error(
                f"rule code {value:g} has a fractional part: hedges (.05 somewhat, .2 very, "
                "...) are not supported",
                line,
            )
        return whole

    def locate(self, problem: str) -> int | None:
        """The line a model validation message is about (the [System] header if unknown)."""
        if m := _RULE_ERROR.match(problem):
            return self.rule_lines[int(m.group(1)) - 1]
        if m := _MF_ERROR.match(problem):
            where = (m.group(1), m.group(2), m.group(3))
            return self.mf_lines.get(where, self.key_lines["[System]"])
        if m := _KEY_ERROR.match(problem):
            return self.key_lines[m.group(1)]
        if problem.startswith("duplicate"):  # duplicate input names, duplicate output names
            seen = set()
            for name, line in self.name_lines:
                if name in seen:
                    return line
                seen.add(name)
        if "at least one input" in problem:
            return self.key_lines["NumInputs"]
        if "at least one output" in problem:
            return self.key_lines["NumOutputs"]
        return self.key_lines["[System]"]


def _strip_comment(line: str) -> str:
    """Drop a ``%`` comment (whole-line or trailing); a ``%`` inside quotes is kept."""
    quoted = False
    for i, ch in enumerate(line):
        if ch == "'":
            quoted = not quoted
        elif ch == "%" and not quoted:
            return line[:i]
    return line


def _clip(text: str, width: int = 60) -> str:
    return text if len(text) <= width else text[: width - 3] + "..."


# ---------------------------------------------------------------------- public API
def loads_fis(text: str, source: str = "<string>") -> FIS:
    """Parse the text of a ``.fis`` file.

    Args:
        text: the file's content.
        source: the name used in error messages (a path, or ``"<string>"``).

    Returns:
        The system. ``FIS.version`` is the file's ``Version`` value, or ``""`` for the
        old format without one.

    Raises:
        FisFormatError: the text is not a valid ``.fis`` file; the message names
            ``source``, the line and the problem.
    """
    return _Reader(source).system(text)


def load_fis(path: str | os.PathLike[str]) -> FIS:
    """Read a ``.fis`` file: UTF-8 (with or without a byte-order mark), or else
    Windows-1252, as MATLAB on Windows writes labels such as ``'Größe'`` (with a
    :class:`~handyman.errors.FisFormatWarning` naming the line of the first such byte).

    Raises:
        FisFormatError: the file is not valid (names the file and line).
        OSError: the file cannot be opened.
    """
    source = os.fspath(path)
    with open(path, "rb") as f:
        data = f.read()
    return loads_fis(decode_fis(data, source), source=source)


def decode_fis(data: bytes, source: str = "<bytes>") -> str:
    """The text of a ``.fis`` file's bytes: UTF-8, or else Windows-1252 with a warning.

    Raises:
        FisFormatError: the bytes are neither (binary data; names the line).
    """
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        first = exc.start
    line = data[:first].count(b"\n") + 1
    # Windows-1252 leaves 0x81 0x8d 0x8f 0x90 0x9d undefined (dropped here, so the length
    # tells); a file that says it is UTF-8 (a BOM) or holds control characters is not text.
    text = data.decode("cp1252", errors="ignore")
    binary = _BINARY.search(text.replace("\r", ""))
    if data.startswith(b"\xef\xbb\xbf") or len(text) != len(data) or binary:
        raise FisFormatError(
            f"not UTF-8 text (byte 0x{data[first]:02x}), nor Windows-1252 text: not a .fis "
            "file, or one saved in another encoding (re-save it as UTF-8)",
            source=source,
            line=line,
        )
    warnings.warn(
        f"{source}:{line}: not UTF-8 (byte 0x{data[first]:02x}); read as Windows-1252 "
        "(Latin-1), as MATLAB on Windows writes it",
        FisFormatWarning,
        stacklevel=3,
    )
    return text


def _fmt(x: float) -> str:
    # Integral values as integers (MATLAB's style); otherwise the shortest exact decimal.
    if x.is_integer() and abs(x) < 2.0**53:
        return str(int(x))
    return repr(x)


def _name(name: str, what: str, where: str, owner: str = "", *, allow_empty: bool = False) -> str:
    if (not name and not allow_empty) or _UNWRITABLE.search(name):
        raise FisFormatError(
            f"cannot write {what} {name!r}{owner}: names must be non-empty and free of quotes, "
            "control characters and any of % = : , [ ] (MATLAB's reader splits on them)"
        )
    if _BLANK.search(name):
        warnings.warn(
            f"{where}: {what} {name!r}{owner} contains a blank: MATLAB's readfis reads it, "
            "GNU Octave's readfis cannot (it splits names on blanks)",
            FisFormatWarning,
            stacklevel=3,
        )
    return name


def dumps_fis(fis: FIS, target: str = "<string>") -> str:
    """The ``.fis`` text of ``fis`` in MATLAB's current (``Version=2.0``) layout.

    Args:
        fis: the system.
        target: the name of what the text is for, in warnings (``TARGET:LINE: ...``).

    Raises:
        FisFormatError: a name cannot be written so that MATLAB reads it back. A name
            with blanks is written, with a :class:`~handyman.errors.FisFormatWarning`
            that GNU Octave's reader cannot read it.
    """
    out: list[str] = []

    def name(value: str, what: str, owner: str = "", *, allow_empty: bool = False) -> str:
        where = f"{target}:{len(out) + 1}"
        return _name(value, what, where, owner, allow_empty=allow_empty)

    out.append("[System]")
    out.append(f"Name='{name(fis.name, 'FIS name', allow_empty=True)}'")
    out += [
        f"Type='{fis.type}'",
        "Version=2.0",
        f"NumInputs={len(fis.inputs)}",
        f"NumOutputs={len(fis.outputs)}",
        f"NumRules={len(fis.rules)}",
        f"AndMethod='{fis.and_method}'",
        f"OrMethod='{fis.or_method}'",
        f"ImpMethod='{fis.imp_method}'",
        f"AggMethod='{fis.agg_method}'",
        f"DefuzzMethod='{fis.defuzz_method}'",
    ]
    for kind, variables in (("Input", fis.inputs), ("Output", fis.outputs)):
        for i, var in enumerate(variables, start=1):
            what = f"{kind.lower()} {var.name!r}"
            out += ["", f"[{kind}{i}]"]
            out.append(f"Name='{name(var.name, f'{kind.lower()} name')}'")
            out += [f"Range=[{_fmt(var.range[0])} {_fmt(var.range[1])}]", f"NumMFs={len(var.mfs)}"]
            for k, mf in enumerate(var.mfs, start=1):
                params = " ".join(_fmt(p) for p in mf.params)
                label = name(mf.name, "MF label", f" of {what}")
                out.append(f"MF{k}='{label}':'{mf.type}',[{params}]")
    out += ["", "[Rules]"]
    for rule in fis.rules:
        ante = " ".join(str(c) for c in rule.antecedent)
        cons = " ".join(str(c) for c in rule.consequent)
        out.append(f"{ante}, {cons} ({_fmt(rule.weight)}) : {rule.connection}")
    return "\n".join(out) + "\n"


def save_fis(fis: FIS, path: str | os.PathLike[str]) -> None:
    """Write ``fis`` to ``path`` as UTF-8 with ``\\n`` line ends (see :func:`dumps_fis`)."""
    text = dumps_fis(fis, target=os.fspath(path))
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        f.write(text)
