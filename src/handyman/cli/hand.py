"""``handyman hand``: robot hands described as data (``docs/hand-file.md``).

Sub-commands:

- ``list``: the shipped hands.
- ``check PATH``: validate a hand (a folder with a ``hand.toml``, the file itself, or a
  shipped hand's name): the hand file alone, then its MJCF scene against it (names,
  limits, couplings, forward kinematics; needs the ``sim`` extra), then every mode's grasp
  through the controller; prints the range of motion per mode and DoF. Exits 1 with
  ``FILE:LINE: field: problem`` on the first thing wrong.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

__all__ = ["register"]


def register(subparsers: Any) -> None:
    """Add the ``hand`` verb and its sub-commands to the top-level parser."""
    parser = subparsers.add_parser(
        "hand",
        help="list the shipped hands or check a hand folder (MJCF + hand.toml)",
        description="Robot hands as data: a folder with an MJCF scene and a hand.toml.",
    )
    sub = parser.add_subparsers(dest="hand_command", metavar="SUBCOMMAND", required=True)
    p = sub.add_parser("list", help="the shipped hands", description="List the shipped hands.")
    p.set_defaults(func=_list)
    p = sub.add_parser(
        "check",
        help="validate a hand and print its range of motion per mode and DoF",
        description="Validate PATH (a hand folder, its hand.toml, or a shipped hand's name): "
        "the hand file, its MJCF scene against it, every grasp through the controller; then "
        "print the range of motion per mode and DoF.",
    )
    p.add_argument("path", metavar="PATH", help="hand folder, hand.toml or shipped name")
    p.add_argument(
        "--no-mjcf",
        action="store_true",
        help="skip the MJCF checks (no MuJoCo needed)",
    )
    p.set_defaults(func=_check)


def _list(args: argparse.Namespace) -> int:
    from ..edges.hands import load_hand, shipped_hands

    for name in shipped_hands():
        hand = load_hand(name)
        print(f"{name}\t{len(hand.fingers)} fingers, {3 * len(hand.fingers)} commanded joints\t"
              f"{hand.description}")  # fmt: skip
    return 0


def _check(args: argparse.Namespace) -> int:
    from ..core.hand.reach import range_of_motion
    from ..edges.hands import load_hand

    hand = load_hand(args.path)
    out = sys.stdout
    names = ", ".join(f"{f.name} ({f.role.value})" for f in hand.fingers)
    print(f"{hand.source}: {hand.name}: {len(hand.fingers)} fingers: {names}", file=out)
    if not args.no_mjcf:
        from ..edges.mujoco.handcheck import check_scene

        model = check_scene(hand)
        print(
            f"MJCF: {model.njnt} joints, {model.nu} actuators; names, limits, couplings and "
            "forward kinematics agree with the hand file",
            file=out,
        )
    for mode, grasp in hand.grasps.items():
        touching = ", ".join(hand.fingers[f].name for f in grasp.fingers)
        note = f" ({grasp.note})" if grasp.note else ""
        print(f"mode {mode.value}: {grasp.object}, {touching}{note}", file=out)
    reach = range_of_motion(hand)
    print("\nrange of motion (controller alone, commanded to ±30 deg / ±15 mm):", file=out)
    print(
        f"{'mode':<7} {'DoF':<4} {'low':>8} {'high':>8}  {'unit':<5}stopped by (low, high)",
        file=out,
    )
    for mode, rows in reach.items():
        for dof, r in rows.items():
            why = ", ".join(w or "-" for w in r.stopped)
            print(
                f"{mode.value:<7} {dof.value:<4} {r.low:8.1f} {r.high:8.1f}  {dof.unit:<5}{why}",
                file=out,
            )
    return 0
