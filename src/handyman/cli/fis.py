"""``handyman fis``: check, evaluate, plot and convert MATLAB ``.fis`` files.

Sub-commands:

- ``check FILE.fis``: validate and summarise; exit 1 with ``FILE:LINE: problem`` if invalid.
- ``eval FILE.fis --inputs IN.csv --out OUT.csv``: evaluate like MATLAB ``evalfis``.
- ``plot FILE.fis --out DIR``: one PNG of membership functions per variable.
- ``convert IN.fis --out OUT.fis``: rewrite any accepted layout as ``Version=2.0``.

The CSV tables are described in :mod:`handyman.apps.fis.table`; the lint, the tables and
the plots are :mod:`handyman.apps.fis`, this module parses the arguments, reads and writes
the files. ``eval`` takes the engine's
path from ``HANDYMAN_ENGINE`` (``auto``, ``numpy`` or ``numba``; the numbers are the same)
and spreads large batches over one thread per CPU.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..apps.fis import findings, membership_figures, parse_inputs, summary, write_outputs
from ..core.fuzzy.engine import Engine
from ..core.fuzzy.fisfile import dumps_fis, load_fis, loads_fis
from ..errors import FisFormatError, HandymanError
from ._engine import batch_pool, engine_backend
from ._output import STDIO, add_force, atomic_output, check_folder, check_output, read_input
from ._types import integer

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from ..core.fuzzy.system import FIS

__all__ = ["findings", "read_inputs", "register", "write_outputs"]

#: ``fis eval --points`` bounds: MATLAB's least, and a grid whose working arrays
#: (rows x rules x points floats) stay well inside memory for thousands of rows.
MIN_POINTS, MAX_POINTS = 2, 100_000
_FIS_HINT = ": not a .fis file, or one saved in another encoding (re-save it as UTF-8)"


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
def _load(path: str) -> FIS:
    """``path``'s FIS; ``-`` reads standard input (named ``<stdin>`` in messages)."""
    if path != STDIO:
        return load_fis(path)
    text = FisFormatError.decode(read_input(path), source="<stdin>", hint=_FIS_HINT)
    return loads_fis(text, source="<stdin>")


def _check(args: argparse.Namespace) -> int:
    print("\n".join(summary(_load(args.file), args.file)))
    return 0


# ---------------------------------------------------------------------- eval
def read_inputs(path: str, names: Sequence[str]) -> NDArray[np.float64]:
    """Read an input CSV (:func:`~handyman.apps.fis.parse_inputs`) into an
    (n_rows, len(names)) array, columns in ``names`` order; ``-`` reads standard input
    (named ``<stdin>`` in messages)."""
    return parse_inputs(read_input(path), names, "<stdin>" if path == STDIO else path)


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
    figures = membership_figures(_load(args.file))
    out = Path(args.out)
    out.mkdir(exist_ok=True)
    for name, fig in figures:
        path = out / name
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
