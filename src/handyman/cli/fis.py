"""``handyman fis``: check, evaluate, plot and convert MATLAB ``.fis`` files.

Sub-commands:

- ``check FILE.fis``: validate and summarise; exit 1 with ``FILE:LINE: problem`` if invalid.
- ``eval FILE.fis --inputs IN.csv --out OUT.csv``: evaluate like MATLAB ``evalfis``.
- ``plot FILE.fis --out DIR``: one PNG of membership functions per variable.
- ``convert IN.fis --out OUT.fis``: rewrite any accepted layout as ``Version=2.0``.

The input CSV has a header row of input names (any order, matched by name the way a user
types them: blanks around and repeated inside a name, and letter case, do not matter
unless two inputs differ only in them) and one frame per row; the output CSV has a header
row of output names and one row per input row, each value written with ``repr`` so it
reads back to the same float. ``eval`` takes the engine's path from ``HANDYMAN_ENGINE``
(``auto``, ``numpy`` or ``numba``; the numbers are the same) and spreads large batches
over one thread per CPU.
"""

from __future__ import annotations

import argparse
import csv
import io
import math
import re
import unicodedata
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import numpy as np

from ..core.fuzzy.engine import Engine
from ..core.fuzzy.fisfile import dumps_fis, load_fis, loads_fis
from ..errors import DataFileError, FisFormatError, HandymanError
from ._engine import batch_pool, engine_backend
from ._output import STDIO, add_force, atomic_output, check_folder, check_output, read_input
from ._types import integer

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from ..core.fuzzy.system import FIS, Variable

__all__ = ["findings", "read_inputs", "register", "write_outputs"]

PLOT_POINTS = 1001  # samples per MF curve; smooth at any figure size
#: ``fis eval --points`` bounds: MATLAB's least, and a grid whose working arrays
#: (rows x rules x points floats) stay well inside memory for thousands of rows.
MIN_POINTS, MAX_POINTS = 2, 100_000
_FIS_HINT = ": not a .fis file, or one saved in another encoding (re-save it as UTF-8)"
EMPTY = "''"  # how an empty method name is shown (as written in the file)
_UNSAFE_FILENAME = re.compile(r"[^A-Za-z0-9_.-]+")


def register(subparsers: Any) -> None:
    """Add the ``fis`` verb and its sub-commands to the top-level parser."""
    parser = subparsers.add_parser(
        "fis",
        help="check, evaluate, plot or convert a MATLAB .fis file",
        description="Work with MATLAB Fuzzy Logic Toolbox .fis files (old and Version=2.0).",
    )
    sub = parser.add_subparsers(dest="fis_command", metavar="SUBCOMMAND", required=True)

    p = sub.add_parser(
        "check",
        help="validate a .fis file and print a summary",
        description="Validate FILE.fis. Prints a summary (variables, sets, rules) and "
        "warnings such as sets no rule uses; exits 1 with FILE:LINE: problem if invalid.",
    )
    p.add_argument("file", metavar="FILE.fis", help="the .fis file to check, or - for stdin")
    p.set_defaults(func=_check)

    p = sub.add_parser(
        "eval",
        help="evaluate a .fis file on the rows of a CSV file, like MATLAB evalfis",
        description="Evaluate FILE.fis on every row of IN.csv (header: input names, any "
        "order) and write OUT.csv (header: output names, full float precision).",
    )
    p.add_argument("file", metavar="FILE.fis", help="the .fis file to evaluate, or - for stdin")
    p.add_argument(
        "--inputs",
        required=True,
        metavar="IN.csv",
        help="CSV with a header row of input names, or - for stdin",
    )
    p.add_argument(
        "--out", required=True, metavar="OUT.csv", help="output CSV path, or - for stdout"
    )
    p.add_argument(
        "--points",
        type=integer(MIN_POINTS, MAX_POINTS),
        default=101,
        metavar="N",
        help=f"output grid size for Mamdani defuzzification, {MIN_POINTS}..{MAX_POINTS} "
        "(default: 101, as MATLAB)",
    )
    p.add_argument(
        "--on-no-rule",
        choices=("warn", "ignore", "error"),
        default="warn",
        help="when no rule fires for a row (output set to mid-range): warn (default), "
        "ignore, or stop with an error",
    )
    add_force(p)
    p.set_defaults(func=_eval)

    p = sub.add_parser(
        "plot",
        help="plot the membership functions of every variable (PNG, needs matplotlib)",
        description="Write one PNG per input and output variable of FILE.fis into DIR, "
        "each showing its membership functions with their labels. Needs the 'plots' extra.",
    )
    p.add_argument("file", metavar="FILE.fis", help="the .fis file to plot")
    p.add_argument("--out", required=True, metavar="DIR", help="directory for the PNG files")
    add_force(p, "PNG files in an existing DIR (default: refuse a folder that is not empty)")
    p.set_defaults(func=_plot)

    p = sub.add_parser(
        "convert",
        help="rewrite a .fis file in MATLAB's current (Version=2.0) layout",
        description="Read IN.fis in any accepted layout (old, Version=2.0, fuzzylite export) "
        "and write it as Version=2.0, readable by MATLAB, Octave and fuzzylite.",
    )
    p.add_argument("file", metavar="IN.fis", help="the .fis file to read, or - for stdin")
    p.add_argument("--out", required=True, metavar="OUT.fis", help="output path, or - for stdout")
    add_force(p)
    p.set_defaults(func=_convert)


# ---------------------------------------------------------------------- check
def findings(fis: FIS) -> list[str]:
    """Things that are legal but probably wrong: unused inputs/sets, no rules, duplicates."""
    out: list[str] = []
    if not fis.rules:
        out.append("the FIS has no rules: every output is always mid-range")
    for kind, variables, column in (
        ("input", fis.inputs, lambda r: r.antecedent),
        ("output", fis.outputs, lambda r: r.consequent),
    ):
        for i, var in enumerate(variables):
            used = {abs(column(rule)[i]) for rule in fis.rules} - {0}
            if fis.rules and not used:
                out.append(f"{kind} {var.name!r} is used by no rule")
                continue
            for k, mf in enumerate(var.mfs, start=1):
                if fis.rules and k not in used:
                    out.append(f"{kind} {var.name!r} MF {mf.name!r} is used by no rule")
    seen: dict[tuple[object, ...], int] = {}
    for i, rule in enumerate(fis.rules, start=1):
        key = (rule.antecedent, rule.consequent, rule.weight, rule.connection)
        if key in seen:
            out.append(f"rule {i} repeats rule {seen[key]}")
        else:
            seen[key] = i
    return out


def _describe(var: Variable) -> str:
    lo, hi = var.range
    sets = ", ".join(f"{mf.name} ({mf.type})" for mf in var.mfs) or "no MFs"
    return f"{var.name!r} [{lo:g} {hi:g}]: {sets}"


def _load(path: str) -> FIS:
    """``path``'s FIS; ``-`` reads standard input (named ``<stdin>`` in messages)."""
    if path != STDIO:
        return load_fis(path)
    text = FisFormatError.decode(read_input(path), source="<stdin>", hint=_FIS_HINT)
    return loads_fis(text, source="<stdin>")


def _check(args: argparse.Namespace) -> int:
    fis = _load(args.file)
    layout = f"Version={fis.version}" if fis.version else "old format, no Version line"
    n_or = sum(1 for r in fis.rules if r.connection == 2)
    methods = zip(
        ("and", "or", "imp", "agg", "defuzz"),
        (fis.and_method, fis.or_method, fis.imp_method, fis.agg_method, fis.defuzz_method),
        strict=True,
    )
    lines = [
        f"{args.file}: valid {fis.type} FIS {fis.name!r} ({layout})",
        "methods: " + " ".join(f"{key}={value or EMPTY}" for key, value in methods),
    ]
    lines += [f"input {i}: {_describe(v)}" for i, v in enumerate(fis.inputs, start=1)]
    lines += [f"output {i}: {_describe(v)}" for i, v in enumerate(fis.outputs, start=1)]
    lines.append(f"rules: {len(fis.rules)} ({len(fis.rules) - n_or} AND, {n_or} OR)")
    found = findings(fis)
    lines += [f"warning: {w}" for w in found] or ["warnings: none"]
    print("\n".join(lines))
    return 0


# ---------------------------------------------------------------------- eval
def read_inputs(path: str, names: Sequence[str]) -> NDArray[np.float64]:
    """Read an input CSV into an (n_rows, len(names)) array, columns in ``names`` order.

    ``path`` ``-`` reads standard input (named ``<stdin>`` in messages).

    Raises:
        DataFileError: text that is not UTF-8, missing or unknown columns, a row of the
            wrong length, or a cell that is not a finite number (names the file, line
            and column).
    """
    if path == STDIO:
        data, path = read_input(path), "<stdin>"
    else:
        data = read_input(path)
    text = DataFileError.decode(data, source=path, hint=": expected a CSV file")
    if "\0" in text:
        line = text[: text.index("\0")].count("\n") + 1
        raise DataFileError("a NUL byte: binary data, not a CSV file", source=path, line=line)
    reader = csv.reader(io.StringIO(text, newline=""))
    header = next(reader, None)
    if header is None:
        raise DataFileError("empty file: expected a header row of input names", source=path)
    columns = _match_columns(header, names, path)  # {input index: column}
    header = [h.strip() for h in header]
    missing = [n for i, n in enumerate(names) if i not in columns]
    unknown = [h for j, h in enumerate(header) if j not in columns.values()]
    if missing or unknown:
        parts = []
        if missing:
            parts.append(f"missing input columns {missing}")
        if unknown:
            parts.append(f"unknown columns {unknown}")
        raise DataFileError(
            "; ".join(parts) + f" (the FIS inputs are {list(names)})", source=path, line=1
        )
    order = [columns[i] for i in range(len(names))]
    rows: list[list[float]] = []
    for row in reader:
        if not row or (len(row) == 1 and not row[0].strip()):
            continue
        line = reader.line_num
        if len(row) != len(header):
            raise DataFileError(
                f"expected {len(header)} cells, got {len(row)}", source=path, line=line
            )
        rows.append([_cell(row[j], path, line, header[j]) for j in order])
    return np.array(rows, dtype=np.float64).reshape(len(rows), len(names))


def _typed(name: str) -> str:
    """A name as a user would type it: no blanks around, single blanks inside, any case."""
    return " ".join(unicodedata.normalize("NFC", name).split()).casefold()


def _match_columns(header: Sequence[str], names: Sequence[str], path: str) -> dict[int, int]:
    """{input index: header column} for the header cells that name an input.

    A cell names the input it equals exactly, or else the one input it equals as typed
    (:func:`_typed`); so ``User`` supplies an input a MATLAB file names ``'User '``. Where
    two inputs differ only in blanks or case, only the exact name is taken.

    Raises:
        DataFileError: two cells name the same input, or a cell names several inputs.
    """
    typed: dict[str, list[int]] = {}
    for i, name in enumerate(names):
        typed.setdefault(_typed(name), []).append(i)
    columns: dict[int, int] = {}
    for j, cell in enumerate(header):
        exact = [i for i, name in enumerate(names) if name == cell or name == cell.strip()]
        candidates = exact or typed.get(_typed(cell), [])
        if len(candidates) > 1:
            alike = [names[i] for i in candidates]
            raise DataFileError(
                f"column {cell.strip()!r} could be any of the inputs {alike}, which differ "
                "only in blanks or letter case; write the name exactly as in the FIS",
                source=path,
                line=1,
            )
        if not candidates:
            continue
        i = candidates[0]
        if i in columns:
            cells = sorted({header[columns[i]].strip(), cell.strip()})
            both = "" if len(cells) == 1 else f" (both name the input {names[i]!r})"
            raise DataFileError(f"duplicate columns {cells}{both}", source=path, line=1)
        columns[i] = j
    return columns


def _cell(text: str, path: str, line: int, column: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise DataFileError(
            f"{text.strip()!r} is not a finite number", source=path, line=line, column=column
        )
    return value


def write_outputs(f: IO[str], names: Sequence[str], Y: Iterable[Sequence[float]]) -> None:
    """Write a header of ``names`` then one row per entry of ``Y`` (``repr`` floats)."""
    writer = csv.writer(f, lineterminator="\n")
    writer.writerow(names)
    for row in Y:
        writer.writerow([repr(float(v)) for v in row])


def _eval(args: argparse.Namespace) -> int:
    check_output(args.out, force=args.force)
    if args.file == STDIO and args.inputs == STDIO:
        raise HandymanError("FILE.fis and --inputs cannot both be standard input (-)")
    fis = _load(args.file)
    X = read_inputs(args.inputs, fis.input_names)  # (n_rows, n_inputs)
    with batch_pool() as pool_map:
        engine = Engine(fis, args.points, backend=engine_backend(), pool_map=pool_map)
        Y = engine.evaluate(X, on_no_rule=args.on_no_rule)  # (n_rows, n_outputs)
    with atomic_output(args.out) as f:
        write_outputs(f, fis.output_names, Y)
    return 0


# ---------------------------------------------------------------------- plot
def _plot(args: argparse.Namespace) -> int:
    check_folder(args.out, force=args.force)
    fis = _load(args.file)
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError:
        raise HandymanError("plotting needs matplotlib: pip install 'handyman[plots]'") from None
    out = Path(args.out)
    out.mkdir(exist_ok=True)
    for kind, variables in (("input", fis.inputs), ("output", fis.outputs)):
        for i, var in enumerate(variables, start=1):
            fig = Figure(figsize=(7, 3.5), layout="constrained")
            FigureCanvasAgg(fig)
            ax = fig.add_subplot()
            lo, hi = var.range
            x = np.linspace(lo, hi, PLOT_POINTS)  # (PLOT_POINTS,)
            for mf in var.mfs:
                if mf.type == "constant":
                    ax.vlines(mf.params[0], 0, 1, linewidth=2, label=mf.name)
                    ax.annotate(mf.name, (mf.params[0], 1.0), ha="center", va="bottom")
                elif mf.type == "linear":
                    coeffs = " ".join(f"{p:g}" for p in mf.params)
                    ax.plot([], [], " ", label=f"{mf.name}: linear [{coeffs}]")
                else:
                    y = mf(x)
                    (curve,) = ax.plot(x, y, label=mf.name)
                    top = np.flatnonzero(y == y.max())  # label the middle of a plateau
                    ax.annotate(
                        mf.name,
                        (float(x[top].mean()), float(y.max())),
                        ha="center",
                        va="bottom",
                        color=curve.get_color(),
                    )
            ax.set_xlim(lo, hi)
            ax.set_ylim(-0.02, 1.12)
            ax.set_xlabel(var.name)
            ax.set_ylabel("membership")
            ax.set_title(f"{fis.name}: {kind} {i} '{var.name}'")
            if var.mfs:
                ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize="small")
            path = out / f"{kind}{i}-{_UNSAFE_FILENAME.sub('_', var.name)}.png"
            with atomic_output(str(path), binary=True) as f:
                fig.savefig(f, dpi=100, format="png")
            print(path)
    return 0


# ---------------------------------------------------------------------- convert
def _convert(args: argparse.Namespace) -> int:
    check_output(args.out, force=args.force)
    try:
        text = dumps_fis(_load(args.file), target="<stdout>" if args.out == "-" else args.out)
    except FisFormatError as exc:
        if exc.source is not None:
            raise
        raise FisFormatError(exc.problem, source=args.file) from None
    with atomic_output(args.out) as f:
        f.write(text)
    return 0
