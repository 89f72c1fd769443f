"""``handyman link``: tools for the link itself: ``keygen`` makes a key for ``--auth``,
``relay`` injects link faults (:mod:`handyman.cli.relay`).

``handyman link keygen --out FILE [--bytes N] [--force]``

Writes a new random key (``N`` bytes from the operating system's CSPRNG, default 32) as
hex to ``FILE`` with mode 0600, refusing to replace an existing file unless ``--force``
and refusing ``-`` (a secret does not go to a terminal or a pipe). The file is written
under a temporary name and renamed, so a failed write leaves no half key.
Give the same file to ``handyman master --auth FILE`` and ``handyman slave --auth FILE``
(copy it to the other machine over a channel you trust). The key is never printed.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from . import relay
from ._output import AtomicPath, add_force, check_output
from ._types import integer

__all__ = ["register"]


def register(subparsers: Any) -> None:
    """Add the ``link`` verb to the top-level parser."""
    from ..edges.net.auth import MAX_KEY_BYTES, MIN_KEY_BYTES

    p = subparsers.add_parser(
        "link",
        help="link tools: make a shared key for the authenticated mode (keygen), relay "
        "the link with seeded faults (relay)",
        description="Tools for the master-slave link.",
    )
    sub = p.add_subparsers(dest="link_command", metavar="TOOL", required=True)
    k = sub.add_parser(
        "keygen",
        help="write a new random key for --auth to a file only you can read",
        description="Write a new random key as hex to FILE (mode 0600) for "
        "`handyman master --auth FILE` and `handyman slave --auth FILE`.",
    )
    k.add_argument("--out", required=True, metavar="FILE", help="where to write the key")
    k.add_argument(
        "--bytes",
        type=integer(MIN_KEY_BYTES, MAX_KEY_BYTES),
        default=32,
        metavar="N",
        help=f"key size in bytes (default 32; at least {MIN_KEY_BYTES})",
    )
    add_force(k, "FILE")
    k.set_defaults(func=_keygen)
    relay.register(sub)


def _keygen(args: argparse.Namespace) -> int:
    from ..edges.net.auth import generate_key, write_key

    check_output(args.out, force=args.force, stdout="the key is a secret")
    with AtomicPath(args.out, mode=0o600) as out:
        write_key(out.temp, generate_key(args.bytes), overwrite=True)
    print(
        f"handyman: link: wrote a {args.bytes}-byte key to {args.out} (mode 600)", file=sys.stderr
    )
    return 0
