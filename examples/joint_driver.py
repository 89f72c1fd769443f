"""A hand driver that follows ``handyman slave --joints-out udp://127.0.0.1:PORT``.

Run it first, then the slave (``docs/joints-out.md``)::

    python examples/joint_driver.py --listen udp://127.0.0.1:9870
    handyman slave --robot sim --joints-out udp://127.0.0.1:9870

It stands in for the loop that would command a real hand: each record's joint targets
(radians, by MJCF joint name) are followed through a first-order low-pass (time constant
``--tau``), which is where a lab would put its own joint controller. Records that arrive
out of order are ignored, lost ones are counted. When no record has come for
``--stale`` seconds the stream is stale: the driver says so and holds its position until
records come again. A record that says ``holding`` repeats the slave's held targets, so
following it moves nothing new. It prints one JSON line per record (and per stale /
resumed event) on standard output, and its ready line ``joint_driver: listening on
udp://HOST:PORT`` on standard error. With ``--until-final`` it exits after the slave's
final record; else on Ctrl-C.
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import socket
import sys
import time

from handyman.core.joints import JointTargets, RecordKind, decode_joints
from handyman.errors import HandymanError

BUFFER = 65536  # bytes: more than any record (a 15-joint one is under 600)


def follow(position: dict[str, float], record: JointTargets, dt: float, tau: float) -> None:
    """Move ``position`` toward the record's targets by a first-order low-pass step."""
    alpha = 1.0 if tau <= 0.0 else 1.0 - math.exp(-max(dt, 0.0) / tau)
    for name, q in zip(record.names, record.q, strict=True):
        p = position.setdefault(name, q)
        position[name] = p + alpha * (q - p)


def emit(event: dict[str, object]) -> None:
    print(json.dumps(event), flush=True)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--listen", default="udp://127.0.0.1:9870", help="udp://HOST:PORT")
    parser.add_argument("--tau", type=float, default=0.05, help="low-pass time constant (s)")
    parser.add_argument("--stale", type=float, default=0.25, help="stale after this many s")
    parser.add_argument("--until-final", action="store_true", help="exit after a final record")
    args = parser.parse_args()
    host, _, port = args.listen.removeprefix("udp://").rpartition(":")
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        sock.bind((host or "127.0.0.1", int(port)))
    except (OSError, ValueError) as exc:
        print(f"joint_driver: cannot listen on {args.listen}: {exc}", file=sys.stderr)
        return 1
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    bound = sock.getsockname()
    print(f"joint_driver: listening on udp://{bound[0]}:{bound[1]}", file=sys.stderr, flush=True)
    position: dict[str, float] = {}
    last: JointTargets | None = None
    last_arrival = time.monotonic()
    stale = False
    lost = 0
    try:
        while True:
            sock.settimeout(max(args.stale - (time.monotonic() - last_arrival), 0.001))
            try:
                data = sock.recv(BUFFER)
            except TimeoutError:
                if last is not None and not stale:
                    stale = True  # hold: position stays where it is
                    emit({"event": "stale", "after": round(time.monotonic() - last_arrival, 3)})
                continue
            try:
                record = decode_joints(data)
            except HandymanError as exc:
                print(f"joint_driver: ignored a datagram: {exc}", file=sys.stderr)
                continue
            if last is not None and record.seq <= last.seq:
                continue  # older than one already followed
            last_arrival = time.monotonic()
            if stale:
                stale = False
                emit({"event": "resumed", "seq": record.seq})
            lost += 0 if last is None else record.seq - last.seq - 1
            follow(position, record, 0.0 if last is None else record.t - last.t, args.tau)
            last = record
            emit(
                {
                    "event": "record",
                    "kind": record.kind.value,
                    "seq": record.seq,
                    "t": record.t,
                    "state": record.state.value,
                    "holding": record.holding,
                    "link_lost": record.link_lost,
                    "lost": lost,
                    "targets": dict(zip(record.names, record.q, strict=True)),
                    "position": position,
                }
            )
            if args.until_final and record.kind is RecordKind.FINAL:
                return 0
    except KeyboardInterrupt:
        return 0
    finally:
        sock.close()


if __name__ == "__main__":
    sys.exit(main())
