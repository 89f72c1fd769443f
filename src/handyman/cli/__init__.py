"""The ``handyman`` command line.

Each verb lives in its own module under :mod:`handyman.cli` and exposes
``register(subparsers)``; the module adds its parser and sets ``func`` to a function
``(args) -> int``. :func:`main` turns every :class:`~handyman.errors.HandymanError`
and file error into a one-line message and a non-zero exit code, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings
from collections.abc import Sequence

from .. import __version__
from ..errors import HandymanError, HandymanWarning

__all__ = ["main"]

# Verb modules, in the order their help is listed (data flow order).
_COMMANDS = (
    "fis",
    "glove",
    "record",
    "gestures",
    "calibrate",
    "recognize",
    "coach",
    "master",
    "slave",
    "link",
    "demo",
    "eval",
)

EXIT_OK = 0
EXIT_ERROR = 1  # bad input, failed check
EXIT_USAGE = 2  # argparse's own code for bad arguments
EXIT_INTERRUPTED = 130


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every verb registered."""
    parser = argparse.ArgumentParser(
        prog="handyman",
        description="Gesture-commanded task-space telemanipulation of a five-fingered hand.",
    )
    parser.add_argument("--version", action="version", version=f"handyman {__version__}")
    parser.add_argument(
        "-q", "--quiet", action="store_true", help="hide warnings (no rule fired, out of range)"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in _COMMANDS:
        importlib.import_module(f"{__name__}.{name}").register(sub)
    return parser


def _show_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: object = None,
    line: str | None = None,
) -> None:
    if issubclass(category, HandymanWarning):
        print(f"handyman: warning: {message}", file=sys.stderr)
    else:
        print(warnings.formatwarning(message, category, filename, lineno, line), file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the process exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return EXIT_USAGE
    warnings.showwarning = _show_warning
    with warnings.catch_warnings():
        if args.quiet:
            warnings.simplefilter("ignore", HandymanWarning)
        try:
            return int(args.func(args) or 0)
        except HandymanError as exc:
            print(f"handyman: error: {exc}", file=sys.stderr)
            return EXIT_ERROR
        except FileNotFoundError as exc:
            print(f"handyman: error: {exc.filename}: no such file", file=sys.stderr)
            return EXIT_ERROR
        except (IsADirectoryError, PermissionError) as exc:
            print(f"handyman: error: {exc.filename}: {exc.strerror}", file=sys.stderr)
            return EXIT_ERROR
        except KeyboardInterrupt:
            print("handyman: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
        except BrokenPipeError:
            return EXIT_OK


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
