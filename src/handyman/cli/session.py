"""``handyman session info|check|replay|export``: use a recorded session file.

``handyman session info SESSION.mcap [--json]``: channels, rates, durations, gaps and
per-stage latency. ``handyman session check SESSION.mcap``: timestamps (monotonic, no
silent rate drift), channel consistency and the stored gesture library; exit 1 on an
error. ``handyman session replay SESSION.mcap [--commands] [--hand NAME] [--library FILE]
[--engine E]``: the recorded glove stream through the current recogniser (or the recorded
commands), the differences, and the slave (and the simulated hand) driven by the result.
``handyman session export SESSION.mcap [MORE.mcap ...] --format lerobot|hdf5 --out DIR
[--rate HZ] [--resample] [--video] [--force]``: a learning dataset; ``--format rosbag2``:
the ROS 2 channels as a bag folder for ``ros2 bag play`` (``docs/sessions.md``).
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from ._output import check_folder
from ._types import add_hand_option, number

__all__ = ["register"]


def register(subparsers: Any) -> None:
    """Add the ``session`` verb and its sub-verbs."""
    p = subparsers.add_parser(
        "session",
        help="inspect, check, replay and export a recorded session file (--record)",
        description="Use a session file written by `master`, `slave` or `demo` --record.",
    )
    sub = p.add_subparsers(dest="session_command", metavar="ACTION", required=True)
    info = sub.add_parser("info", help="channels, rates, gaps and per-stage latency")
    info.add_argument("file", metavar="SESSION.mcap")
    info.add_argument("--json", action="store_true", help="print the summary as JSON")
    info.set_defaults(func=_info, parser=info)
    check = sub.add_parser("check", help="validate timestamps, rates, channels and library")
    check.add_argument("file", metavar="SESSION.mcap")
    check.set_defaults(func=_check, parser=check)
    replay = sub.add_parser(
        "replay", help="re-run the recorded glove stream (or commands) and report differences"
    )
    replay.add_argument("file", metavar="SESSION.mcap")
    replay.add_argument(
        "--commands",
        action="store_true",
        help="replay the recorded commands as sent, without re-recognising",
    )
    add_hand_option(replay, "also drive ")
    replay.add_argument(
        "--library", metavar="FILE", help="recognise with this library (default: the file's)"
    )
    replay.add_argument(
        "--engine", choices=("fuzzy", "command"), help="recogniser (default: the recorded one)"
    )
    replay.add_argument("--json", action="store_true", help="print the result as JSON")
    replay.set_defaults(func=_replay, parser=replay)
    export = sub.add_parser("export", help="write a LeRobot or HDF5 learning dataset")
    export.add_argument("files", nargs="+", metavar="SESSION.mcap")
    export.add_argument(
        "--format",
        required=True,
        choices=("lerobot", "hdf5", "rosbag2"),
        help="lerobot: LeRobot v2 dataset; hdf5: robomimic-style HDF5; rosbag2: the ROS 2 "
        "channels as a bag folder for ros2 bag play (one per session)",
    )
    export.add_argument("--out", required=True, metavar="DIR")
    export.add_argument(
        "--rate",
        type=number(0.0, lo_open=True, what="a rate in Hz"),
        metavar="HZ",
        help="the dataset's rate (default: the sessions' glove rate)",
    )
    export.add_argument(
        "--resample",
        action="store_true",
        help="resample sessions recorded at another rate (refused without it)",
    )
    export.add_argument(
        "--video",
        action="store_true",
        help="with --format lerobot: also the hand's camera per episode, rendered from the "
        "recorded scene poses (MuJoCo offscreen on the CPU: slow, docs/sessions.md has "
        "the cost)",
    )
    export.add_argument(
        "--force", action="store_true", help="reuse an existing output folder that is not empty"
    )
    export.set_defaults(func=_export, parser=export)


def _read(path: str) -> Any:
    from ..edges.session import read_session

    return read_session(path)


def _ms(x: dict[str, float] | None) -> str:
    if x is None:
        return "-"
    return (
        f"p50 {x['p50_ms']:.2f} ms, p95 {x['p95_ms']:.2f} ms, p99 {x['p99_ms']:.2f} ms (n={x['n']})"
    )


def _info(args: argparse.Namespace) -> int:
    from ..apps.session.summary import summarise

    s = summarise(_read(args.file))
    if args.json:
        print(json.dumps(s, indent=2))
        return 0
    print(
        f"{s['file']}: {s['size_bytes'] / 1e6:.2f} MB, sides {'+'.join(s['sides'])}, "
        f"{s['duration_s']:.1f} s"
    )
    if s["engine"]:
        lib = (s["library_sha256"] or "")[:12]
        print(
            f"master: {s['engine']} recogniser, {s['glove']} at {s['rate_hz']:g} Hz, "
            f"speed {s['speed']:g}, library sha256 {lib}…"
        )
    for side, c in s["clocks"].items():
        extra = ""
        if c.get("min_link_delay_ns") is not None:
            extra = f", smallest link delay {c['min_link_delay_ns'] / 1e6:.3f} ms"
        print(
            f"clock {side}: {c['host']}, {c.get('method', 'anchor')}, "
            f"shift {c.get('shift_ns', 0)} ns{extra}"
        )
    print(f"{'channel':24} {'count':>7} {'s':>8} {'Hz':>8} {'median ms':>10} {'max ms':>9} gaps")
    for c in s["channels"]:
        print(
            f"{c['topic']:24} {c['count']:7d} {c['duration_s']:8.2f} {c['rate_hz']:8.2f} "
            f"{c['median_interval_ms']:10.3f} {c['max_interval_ms']:9.2f} {c['gaps']}"
        )
    for topic, why in s["absent"].items():
        print(f"{topic:24} absent: {why}")
    print("latency per stage:")
    for stage, x in s["latency"].items():
        print(f"  {stage.replace('_', ' '):28} {_ms(x)}")
    for side, r in s["recorders"].items():
        print(
            f"recorder {side}: at most {r['max_backlog']} records queued, fell behind "
            f"{r['behind_events']} times, {r['dropped']} dropped"
        )
    return 0


def _check(args: argparse.Namespace) -> int:
    from ..apps.session.check import check_session

    findings = check_session(_read(args.file))
    for f in findings:
        print(f"handyman: session check: {args.file}: {f}", file=sys.stderr)
    errors = sum(f.level == "error" for f in findings)
    if errors:
        print(f"{args.file}: {errors} errors", file=sys.stderr)
        return 1
    warnings = len(findings)
    print(f"{args.file}: ok" + (f" ({warnings} warnings)" if warnings else ""))
    return 0


def _replay(args: argparse.Namespace) -> int:
    from ..apps.session.replay import replay_session

    lib = None
    if args.library:
        from ..edges.library import load_library

        lib = load_library(args.library)
    if args.commands and (args.library or args.engine):
        args.parser.error("--commands replays the recorded bytes: --library/--engine do not apply")
    r = replay_session(
        _read(args.file), commands=args.commands, library=lib, engine=args.engine, hand=args.hand
    )
    if args.json:
        from dataclasses import asdict

        print(json.dumps(asdict(r), indent=2))
        return 0
    print(f"{args.file}: {r.mode} replay of {r.frames} frames")
    if r.mode == "recognise":
        print(
            f"differences from the recording: {r.gesture_differences} gestures, "
            f"{r.byte_differences} sent bytes"
        )
        for d in r.differences:
            print(f"  frame {d.frame} (t {d.t:.3f} s): {d.what} {d.recorded!r} -> {d.replayed!r}")
    print("slave states: " + ", ".join(f"{name}@{i}" for name, i in r.slave_states))
    print(f"slave final: {r.final['state']} {r.final['manipulation'] or ''}".rstrip())
    if r.hand is not None:
        print(f"hand {r.hand}: final object {r.hand_final.get('object')}")
    return 0


def _export(args: argparse.Namespace) -> int:
    from ..apps.session.export import export_sessions

    if args.format == "rosbag2" and (args.rate is not None or args.resample):
        args.parser.error("--rate and --resample do not go with --format rosbag2")
    check_folder(args.out, force=args.force, option="--out")
    sessions = [_read(f) for f in args.files]
    out = export_sessions(
        sessions,
        args.format,
        args.out,
        rate=args.rate,
        resample=args.resample,
        video=args.video,
    )
    print(out)
    return 0
