"""The default hand: the one :class:`~handyman.core.hand.kinematics.FingerKinematics` and
:class:`~handyman.core.hand.controller.HandController` mean when given none.

Core reads no files, so it does not know where the shipped hands are: the edge that reads
hand folders (:mod:`handyman.edges.hands`, imported with the package) provides the
default with :func:`provide_default_hand`, and :func:`default_hand` asks for it the first
time it is needed.
"""

from __future__ import annotations

from collections.abc import Callable

from .spec import HandSpec

__all__ = ["DEFAULT_HAND_NAME", "default_hand", "provide_default_hand"]

#: The shipped hand used when none is given (the 15-DoF ``hand15``, after the DLR/HIT
#: Hand II).
DEFAULT_HAND_NAME = "hand15"

_provider: Callable[[], HandSpec] | None = None
_default: HandSpec | None = None


def provide_default_hand(provider: Callable[[], HandSpec]) -> None:
    """Set how the default hand is obtained (called once by :mod:`handyman.edges.hands`);
    the hand is asked for on first use and then kept."""
    global _provider, _default
    _provider, _default = provider, None


def default_hand() -> HandSpec:
    """The default hand.

    Raises:
        RuntimeError: nothing provides one (``handyman.edges.hands`` was never imported;
            importing ``handyman`` imports it).
    """
    global _default
    if _default is None:
        if _provider is None:
            raise RuntimeError(
                "no default hand: import handyman.edges.hands or pass the hand explicitly"
            )
        _default = _provider()
    return _default
