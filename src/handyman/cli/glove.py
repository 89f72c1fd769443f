"""``handyman glove``: what is connected (``info``), and a CyberGlove emulator (``emulate``).

``glove info URL`` opens any source (``serial://``, ``replay://``, ``ninapro://``,
``sim://``), says what it is and shows a live line of raw values; ``--frames N`` stops
after N frames. ``glove emulate --from URL`` serves the source as a byte-level CyberGlove
on a pseudo-terminal, prints the pty's path on stdout, and runs until Ctrl-C or the end
of the source.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from ..errors import GloveError, OutputError
from ._output import add_force, check_output
from ._types import integer

if TYPE_CHECKING:
    from ..edges.glove.source import GloveSource

__all__ = ["LiveLine", "register"]


class LiveLine:
    """A status line: rewritten in place on a terminal, printed as lines otherwise.

    On a terminal the line is refreshed at most every ``interval`` wall-clock seconds;
    elsewhere a line is printed when the caller's ``key`` (e.g. source time) advanced by
    ``interval``, so output does not depend on how fast the source runs.
    """

    def __init__(self, stream: TextIO, interval: float) -> None:
        self.stream = stream
        self.interval = interval
        self.tty = stream.isatty()
        self._last: float | None = None
        self._width = 0

    def show(self, text: str, key: float, *, force: bool = False) -> None:
        """Show ``text`` if it is time to (``force``: always)."""
        now = time.monotonic() if self.tty else key
        if not force and self._last is not None and now - self._last < self.interval - 1e-9:
            return
        self._last = now
        if self.tty:
            pad = max(0, self._width - len(text))
            self.stream.write("\r" + text + " " * pad)
            self._width = len(text)
        else:
            self.stream.write(text + "\n")
        self.stream.flush()

    def done(self) -> None:
        """End the line on a terminal."""
        if self.tty and self._width:
            self.stream.write("\n")
            self.stream.flush()
            self._width = 0


def _describe(source: GloveSource) -> str:
    from ..edges.glove.serial import SerialGlove

    text = f"{source.url}: {source.sensors} sensors, {source.rate:g} Hz"
    if isinstance(source, SerialGlove):
        layout = source.layout
        text += (
            f", {source.mode} mode, status byte {'on' if layout.status else 'off'}, "
            f"timestamp {'on' if layout.timestamp else 'off'}, {layout.size}-byte frames"
        )
    return text


def _info(args: argparse.Namespace) -> int:
    from ..core.sensors import sensor_names
    from ..edges.glove import open_glove

    out = sys.stdout
    with open_glove(args.url) as source:
        print(_describe(source), file=out)
        print("values in order: " + " ".join(sensor_names(source.sensors)), file=out)
        line = LiveLine(out, 0.1)
        count = 0
        try:
            for frame in source:
                count += 1
                text = f"{frame.t:9.3f} s  " + " ".join(f"{v:3d}" for v in frame.values.tolist())
                if frame.button is not None:
                    text += f"  button {int(frame.button)}"
                if frame.label is not None:
                    text += f"  {frame.label}"
                last = args.frames is not None and count >= args.frames
                line.show(text, frame.t, force=last or count == 1)
                if last:
                    break
        except KeyboardInterrupt:
            pass
        finally:
            line.done()
        print(f"{source.stats}", file=out)
    return 0


def _faults(text: str) -> object:
    from ..edges.glove.emulator import Faults

    try:
        return Faults.parse(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _check_link(path: str, *, force: bool) -> None:
    """``--link PATH`` replaces a stale symlink; anything else there is refused (a file
    unless ``--force``; a device or folder always), because the emulator removes it."""
    link = Path(path)
    if link.is_symlink():
        return
    if link.exists() and not link.is_file() and not link.is_dir():
        raise OutputError("exists and is not a file or a symlink; give another path", path=path)
    check_output(path, force=force, option="--link", stdout="a link is a path")


def _emulate(args: argparse.Namespace) -> int:
    from ..edges.glove import open_glove
    from ..edges.glove.emulator import GloveEmulator

    if args.link is not None:
        _check_link(args.link, force=args.force)
    source = open_glove(args.source, paced=False)  # the emulator paces by its sample period
    with (
        source,
        GloveEmulator(
            source, sensors=source.sensors, rate=source.rate, faults=args.faults, link=args.link
        ) as emulator,
    ):
        print(emulator.port, flush=True)
        where = f" (link {args.link})" if args.link else ""
        print(
            f"emulating a {source.sensors}-sensor CyberGlove on {emulator.port}{where} "
            f"from {args.source}; Ctrl-C stops",
            file=sys.stderr,
            flush=True,
        )
        interrupted = False
        try:
            while not emulator.wait(0.2):
                pass
        except KeyboardInterrupt:
            interrupted = True
        core = emulator.core
        counts: dict[str, int] = {}
        for _, kind in core.log:
            counts[kind] = counts.get(kind, 0) + 1
        faults = ", ".join(f"{k} {v}" for k, v in sorted(counts.items())) or "none"
        why = "interrupted" if interrupted else f"source {core.state}"
        print(f"{why}: sent {core.sent} frames; faults injected: {faults}", file=sys.stderr)
        if emulator.error is not None:
            raise GloveError(f"emulator stopped: {emulator.error}")
    return 0


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``glove info`` and ``glove emulate``."""
    parser = subparsers.add_parser(
        "glove",
        help="inspect a glove source, or emulate a CyberGlove on a pty",
        description="Inspect a glove source (info), or serve one as a byte-level "
        "CyberGlove on a pseudo-terminal (emulate). Sources: serial:///dev/ttyUSB0, "
        "replay://FILE.csv, ninapro://FILE.mat, sim://SCENARIO (see docs/glove.md).",
    )
    sub = parser.add_subparsers(dest="glove_command", metavar="SUBCOMMAND", required=True)

    info = sub.add_parser(
        "info",
        help="what is connected: sensors, rate and a live line of raw values",
        description="Open URL, print what it is, then a live line of raw values "
        "(a line per 0.1 s of glove time when not on a terminal) and the counters.",
    )
    info.add_argument("url", metavar="URL", help="glove source URL")
    info.add_argument("--frames", type=integer(1), metavar="N", help="stop after N frames")
    info.set_defaults(func=_info)

    emulate = sub.add_parser(
        "emulate",
        help="serve a source as a byte-level CyberGlove on a pseudo-terminal",
        description="Serve the frames of --from URL as a CyberGlove speaking the serial "
        "protocol on a pty. Prints the pty path on stdout; runs until Ctrl-C or the end "
        "of the source (then the port closes, like a pulled cable).",
    )
    emulate.add_argument("--from", dest="source", required=True, metavar="URL", help="source URL")
    emulate.add_argument(
        "--faults",
        type=_faults,
        default=None,
        metavar="SPEC",
        help="faults to inject, e.g. garbage=0.05,drop=0.01,zero=0.01,sample-error=0.02,"
        "unplug-after=N,mute-after=N,hangup-after=N,seed=S",
    )
    emulate.add_argument("--link", metavar="PATH", help="also create a symlink PATH to the pty")
    add_force(emulate, "a file at --link PATH (a symlink there is always replaced)")
    emulate.set_defaults(func=_emulate)
