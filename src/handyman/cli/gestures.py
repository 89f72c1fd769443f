"""``handyman gestures``: inspect, check and export a gesture library.

Sub-commands:

- ``check [--library FILE]``: prove uniqueness. For every pair of gestures, the largest strength
  with which both can fire on one frame (exact, from the membership functions); exit 1
  when a pair admissible in a common master state exceeds ``--threshold``, or when a
  gesture's own prototype is not recognised as that gesture alone.
- ``list [--library FILE]``: one line per gesture.
- ``show NAME [--library FILE]``: one gesture in full.
- ``export-fis [--library FILE] [--out FILE] [--force]``: the generated MATLAB ``.fis``.

The library defaults to the shipped one (``handyman/data/gestures/handyman.toml``);
``check``, ``list`` and ``export-fis`` also take it positionally, as they always did.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

import numpy as np

from ..core.features import ANGLE_INPUTS, FEATURE_NAMES
from ..core.gestures import (
    DEFAULT_THRESHOLD,
    MASTER_STATES,
    GestureLibrary,
    OverlapReport,
    check_uniqueness,
)
from ..core.vocabulary import MasterState
from ..edges.library import load_library
from ._engine import engine_backend
from ._output import STDIO, AtomicPath, add_force, check_output
from ._types import number

__all__ = ["prototype_failures", "register"]


def register(subparsers: Any) -> None:
    """Add the ``gestures`` verb and its sub-commands to the top-level parser."""
    parser = subparsers.add_parser(
        "gestures",
        help="check, list, show or export the gesture library",
        description="Work with a gesture library (TOML); --library FILE, default the shipped one.",
    )
    sub = parser.add_subparsers(dest="gestures_command", metavar="SUBCOMMAND", required=True)

    p = sub.add_parser(
        "check",
        help="prove that no two gestures of a state can fire together",
        description="For every pair of gestures, compute from the membership functions the "
        "largest strength with which both can fire on one frame (AND rules over inputs "
        "taken as independent: min over inputs of max_x min(muA, muB), exact for the "
        "triangles, maximised over rule pairs). Prints the matrix; values in parentheses "
        "belong to pairs that share no master state. Also checks that each gesture's "
        "prototype is recognised as that gesture alone. Exits 1 if a pair sharing a state "
        f"exceeds THRESHOLD (default {DEFAULT_THRESHOLD}) or a prototype fails.",
    )
    _add_library(p)
    p.add_argument(
        "--threshold",
        type=number(0.0, 1.0),
        default=DEFAULT_THRESHOLD,
        metavar="T",
        help=f"largest overlap allowed between gestures of one state (default {DEFAULT_THRESHOLD})",
    )
    p.set_defaults(func=_check)

    p = sub.add_parser("list", help="one line per gesture", description="List the gestures.")
    _add_library(p)
    p.set_defaults(func=_list)

    p = sub.add_parser("show", help="one gesture in full", description="Show one gesture.")
    p.add_argument("name", metavar="NAME", help="gesture name (see 'gestures list')")
    p.add_argument("--library", metavar="FILE", help="library TOML file (default: shipped)")
    p.set_defaults(func=_show, parser=p)

    p = sub.add_parser(
        "export-fis",
        help="write the generated MATLAB .fis",
        description="Generate the library's FIS (every gesture, every state) and write it "
        "as a MATLAB .fis file (Version=2.0).",
    )
    _add_library(p)
    p.add_argument("--out", default="-", metavar="FILE", help="output path, or - for stdout")
    add_force(p)
    p.set_defaults(func=_export)


def _add_library(p: Any) -> None:
    """``--library FILE``, and the positional ``LIBRARY`` kept for compatibility."""
    p.add_argument("--library", metavar="FILE", help="library TOML file (default: shipped)")
    p.add_argument("positional_library", nargs="?", metavar="LIBRARY", help=argparse.SUPPRESS)
    p.set_defaults(parser=p)


def _library(args: argparse.Namespace) -> GestureLibrary:
    path = args.library
    given = getattr(args, "positional_library", None)
    if given is not None:
        if path is not None and path != given:
            args.parser.error(f"two libraries: {given} and --library {path}; give one")
        path = given
    return load_library(path)


# ---------------------------------------------------------------------- check
def prototype_failures(lib: GestureLibrary) -> list[str]:
    """Frames built from each gesture's prototype that are not recognised as it alone.

    Static gestures: the prototype with every rate 0. Manipulations: the prototype with
    the tested joints moving at the peak of each rate set, in both directions. Each
    frame is tried with all gestures admissible (state None) and in every state where
    the gesture is admissible. Returns one description per failure.
    """
    from ..core.recognizers.fuzzy import FuzzyRecognizer

    rec = FuzzyRecognizer(lib, backend=engine_backend())
    rate_var = lib.inputs[len(ANGLE_INPUTS)]
    speeds = sorted(float(mf.params[1]) for mf in rate_var.mfs if mf.params[1] > 0)
    failures = []
    for name, g in lib.gestures.items():
        proto = lib.prototype(name)
        base = np.zeros(len(FEATURE_NAMES))
        base[: len(ANGLE_INPUTS)] = [proto[j] for j in ANGLE_INPUTS]
        frames, what = [base], ["still"]
        if g.motion is not None:
            frames, what = [], []
            for sign in (1, -1):
                for v in speeds:
                    x = base.copy()
                    for j, d in g.motion.joints:
                        x[FEATURE_NAMES.index(f"D_{j}")] = sign * d * v
                    frames.append(x)
                    what.append(f"rate {sign * v:+g}")
        F = np.array(frames)  # (k, 22)
        for state in (None, *g.admissible):
            r = rec.recognize(F, state)
            for k, got in enumerate(r.gestures):
                if got != name:
                    fired = [n for n, s in zip(r.names, r.strengths[k], strict=True) if s > 0]
                    failures.append(
                        f"{name} prototype ({what[k]}) in state {state or 'any'}: got "
                        f"{got or 'none'} (sets firing: {', '.join(fired) or 'none'})"
                    )
    return failures


def format_matrix(report: OverlapReport) -> str:
    """The overlap matrix as text: rows named, columns numbered."""
    names = report.names
    width = max(len(n) for n in names)
    lines = [" " * (width + 4) + "".join(f"{i + 1:>7}" for i in range(len(names)))]
    for i, a in enumerate(names):
        cells = []
        for j in range(len(names)):
            if i == j:
                cells.append(f"{'-':>7}")
                continue
            v = f"{report.matrix[i, j]:.3f}"
            v = v[1:] if v.startswith("0.") else v
            cells.append(f"{v:>7}" if report.shared[i, j] else f"{'(' + v + ')':>7}")
        lines.append(f"{i + 1:>2}  {a:<{width}}" + "".join(cells))
    return "\n".join(lines)


def _check(args: argparse.Namespace) -> int:
    lib = _library(args)
    report = check_uniqueness(lib, args.threshold)
    print(
        f"library {lib.name} ({lib.source}): {len(lib.names)} gestures, "
        f"{len(lib.fis().rules)} rules"
    )
    print("largest joint firing strength of each pair (exact; parentheses: no common state)")
    print(format_matrix(report))
    shared = report.max_shared()
    pair = _worst(report, shared_only=True)
    print(
        f"largest among pairs sharing a state: {shared:.4f}{pair}; threshold {report.threshold:g}"
    )
    print(f"largest among all pairs: {report.max_any():.4f}{_worst(report, shared_only=False)}")
    failures = prototype_failures(lib)
    for a, b, v in report.violations:
        states = sorted(
            set(lib.gestures[a].admissible) & set(lib.gestures[b].admissible),
            key=MASTER_STATES.index,
        )
        print(
            f"FAIL: {a} and {b} can both fire at {v:.4f} (> {report.threshold:g}), "
            f"both admissible in {', '.join(states)}"
        )
    for f in failures:
        print(f"FAIL: {f}")
    if report.violations or failures:
        return 1
    print("OK: unique within every state; every prototype is recognised alone")
    return 0


def _worst(report: OverlapReport, *, shared_only: bool) -> str:
    pair = report.worst(shared_only=shared_only)
    if pair is None:
        return ""
    return f" ({pair[0]}/{pair[1]}, told apart on {report.witness[pair].input})"


# ---------------------------------------------------------------------- list / show
def _list(args: argparse.Namespace) -> int:
    lib = _library(args)
    print(f"{'code':>4}  {'name':<12}  {'kind':<12}  {'dof':<3}  {'rules':>5}  admissible")
    for name, g in lib.gestures.items():
        dof = g.motion.dof if g.motion else "-"
        states = " ".join(MasterState(s).abbrev for s in g.admissible)
        print(
            f"{g.code:>4}  {name:<12}  {g.kind:<12}  {dof:<3}  {len(lib.rules_for(name)):>5}  "
            f"{states}"
        )
    legend = ", ".join(f"{s.abbrev}={s.value}" for s in MasterState)
    print(f"states: {legend}")
    return 0


def _show(args: argparse.Namespace) -> int:
    lib = _library(args)
    g = lib.gesture(args.name)
    proto = lib.prototype(g.name)
    print(f"{g.name}: code {g.code}, {g.kind}")
    if g.description:
        print(f"  {g.description}")
    if g.source:
        print(f"  source: {g.source}")
    print(f"  admissible in: {', '.join(g.admissible)}")
    print(f"  rules: {len(lib.rules_for(g.name))}")
    print("  posture (joint: labels -> prototype count):")
    for j in ANGLE_INPUTS:
        labels = " or ".join(g.posture[j]) if j in g.posture else "don't care"
        print(f"    {j:<6} {labels:<14} -> {proto[j]:g}")
    if g.still:
        print(f"  still (rate in the still set): {', '.join(g.still)}")
    if g.motion is not None:
        m = g.motion
        moving = ", ".join(f"{j} {'+' if d > 0 else '-'}" for j, d in m.joints)
        print(f"  motion: {moving}; rates tested: {', '.join(m.rates)}")
        print(f"  drives {m.dof}, displacement measured on {m.measured_on}")
    return 0


# ---------------------------------------------------------------------- export
def _export(args: argparse.Namespace) -> int:
    from ..core.fuzzy.fisfile import dumps_fis, save_fis

    check_output(args.out, force=args.force)
    lib = _library(args)
    fis = lib.fis()
    if args.out == STDIO:
        sys.stdout.write(dumps_fis(fis))
    else:
        with AtomicPath(args.out) as out:
            save_fis(fis, out.temp)
        print(f"wrote {args.out}: {len(fis.rules)} rules", file=sys.stderr)
    return 0
