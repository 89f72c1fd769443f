"""``python -m handyman.cli.viewer``: watch a scripted session on the simulated hand.

The session (:func:`handyman.apps.hand_tour.tour`: grasp in the chosen mode, every DoF in
turn, release) plays in real time in a live view
(:func:`handyman.edges.mujoco.viewer.open_view`); ``docs/hand.md`` shows how. The old
``python -m handyman.hand.viewer`` runs this too.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from ._types import add_hand_option

__all__ = ["main"]


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m handyman.cli.viewer``: watch a scripted session in real time."""
    from ..apps.hand_tour import play, tour
    from ..core.vocabulary import Mode
    from ..edges.mujoco.sim import SimRobot
    from ..edges.mujoco.viewer import BrowserView, open_view

    p = argparse.ArgumentParser(prog="python -m handyman.cli.viewer", description=main.__doc__)
    p.add_argument("--view", choices=("auto", "native", "browser"), default="auto")
    p.add_argument(
        "--port",
        type=int,
        default=None,
        help="browser view port (default 8765, or a free one when it is taken)",
    )
    p.add_argument("--mode", choices=[m.value for m in Mode], default="3")
    p.add_argument("--loops", type=int, default=1, help="times to play the session")
    add_hand_option(p)
    args = p.parse_args(argv)
    from ..edges.hands import load_hand

    robot = SimRobot(hand=load_hand(args.hand))
    port = 8765 if args.port is None else args.port
    view = open_view(robot, args.view, port=port, fallback=args.port is None)
    if isinstance(view, BrowserView):
        print(f"handyman: live view at {view.url}", flush=True)
    try:
        play(robot, tour(Mode(args.mode)), args.loops)
    except KeyboardInterrupt:
        pass
    finally:
        view.close()
        robot.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
