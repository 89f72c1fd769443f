"""The live page a person watches a running side on (``--view browser``).

:mod:`~handyman.edges.live.state` holds the snapshot, its JSON and the rolling history
(pure), :mod:`~handyman.edges.live.page` the HTML, :mod:`~handyman.edges.live.server` the
sampler thread and HTTP server, :mod:`~handyman.edges.live.sides` what each side's
snapshot is read from.
"""

from .page import page_html
from .server import LOOPBACK, LiveServer
from .state import (
    GLOVE_RATE,
    History,
    LinkHealth,
    LiveState,
    implied_gesture,
    master_label,
    state_json,
)

__all__ = [
    "GLOVE_RATE",
    "LOOPBACK",
    "History",
    "LinkHealth",
    "LiveServer",
    "LiveState",
    "implied_gesture",
    "master_label",
    "page_html",
    "state_json",
]
