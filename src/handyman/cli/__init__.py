"""The ``handyman`` command line.

Each verb lives in its own module under :mod:`handyman.cli` and exposes
``register(subparsers)``; the module adds its parser and sets ``func`` to a function
``(args) -> int``. :func:`main` is the one error boundary: every
:class:`~handyman.errors.HandymanError` and file error becomes a one-line message and a
non-zero exit code, never a traceback. Outputs follow :mod:`handyman.cli._output`.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import sys
import warnings
from collections.abc import Sequence
from typing import NoReturn

from .. import __version__
from ..errors import HandymanError, HandymanWarning, SourceURLError

__all__ = ["main"]

# Verb modules, in the order their help is listed (data flow order).
_COMMANDS = (
    "fis",
    "hand",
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
    "session",
)

EXIT_OK = 0
EXIT_ERROR = 1  # bad input, failed check
EXIT_USAGE = 2  # argparse's own code for bad arguments
EXIT_INTERRUPTED = 130


GETTING_STARTED = "start with `handyman demo` (the whole system on one machine, with a report)"
_QUIET_HELP = "hide warnings (no rule fired, out of range)"


class _Parser(argparse.ArgumentParser):
    """argparse with one-line usage errors (exit 2): what is wrong, and where help is."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see `{self.prog} --help`)\n")


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every verb registered (sub-parsers share its class)."""
    parser = _Parser(
        prog="handyman",
        description="Gesture-commanded task-space telemanipulation of a five-fingered hand.",
        epilog=f"{GETTING_STARTED[0].upper()}{GETTING_STARTED[1:]}; every command has --help. "
        "Exit codes: 0 done, 1 bad input or a failed check, 2 bad arguments, 130 interrupted.",
    )
    parser.add_argument("--version", action="version", version=f"handyman {__version__}")
    parser.add_argument("-q", "--quiet", action="store_true", help=_QUIET_HELP)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in _COMMANDS:
        importlib.import_module(f"{__name__}.{name}").register(sub)
    _add_global_flags(parser)
    return parser


def _add_global_flags(parser: argparse.ArgumentParser) -> None:
    """Accept the global flags after any (sub-)command too: ``handyman fis eval -q ...``.

    Their default is SUPPRESS so that a sub-parser never resets what the top level set.
    """
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for child in action.choices.values():
                child.add_argument(
                    "-q", "--quiet", action="store_true", default=argparse.SUPPRESS,
                    help=_QUIET_HELP,
                )  # fmt: skip
                _add_global_flags(child)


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


def _describe(exc: OSError) -> str:
    """``PATH: reason`` for an error about a file (naming the folder when it is the folder
    that is missing), else the reason alone."""
    reason = exc.strerror or str(exc)
    if exc.filename is None:
        return reason
    name = os.fsdecode(exc.filename)
    if isinstance(exc, FileNotFoundError):
        folder = os.path.dirname(name)
        if folder and not os.path.isdir(folder):
            return f"{folder}: no such folder (for {name})"
        reason = "no such file"
    return f"{name}: {reason}"


def _fail(message: str) -> int:
    print(f"handyman: error: {message}", file=sys.stderr)
    return EXIT_ERROR


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the process exit code.

    The one error boundary: every :class:`~handyman.errors.HandymanError`, ``OSError``
    (a missing file, a full disk, an I/O error), ``MemoryError`` and
    ``UnicodeDecodeError`` becomes ``handyman: error: PATH: reason`` (or ``handyman:
    error: reason``) on one line and exit 1; argument mistakes exit 2 (argparse, and a
    :class:`~handyman.errors.SourceURLError`: a glove URL is an argument).
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_usage(sys.stderr)
        print(
            f"handyman: {GETTING_STARTED}; `handyman --help` lists every command", file=sys.stderr
        )
        return EXIT_USAGE
    warnings.showwarning = _show_warning
    with warnings.catch_warnings():
        if args.quiet:
            warnings.simplefilter("ignore", HandymanWarning)
        try:
            code = int(args.func(args) or 0)
            _flush_stdout()  # a full disk behind stdout is reported here, not at exit
            return code
        except SourceURLError as exc:  # a glove URL is an argument: a mistake in it is one
            _fail(str(exc))
            return EXIT_USAGE
        except HandymanError as exc:
            return _fail(str(exc))
        except BrokenPipeError:
            _quiet_stdout()
            return EXIT_OK
        except OSError as exc:
            return _fail(_describe(exc))
        except MemoryError as exc:
            detail = str(exc)
            return _fail("out of memory" + (f": {detail}" if detail else ""))
        except UnicodeDecodeError as exc:
            byte = exc.object[exc.start : exc.start + 1].hex()
            return _fail(f"not UTF-8 text (byte 0x{byte} at offset {exc.start})")
        except KeyboardInterrupt:
            print("handyman: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED


def _flush_stdout() -> None:
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        raise
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror, "<stdout>") from None


def _quiet_stdout() -> None:
    """After a closed pipe, point stdout at /dev/null so the exit flush stays silent."""
    with contextlib.suppress(OSError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
