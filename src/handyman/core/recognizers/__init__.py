"""The recognisers: the fuzzy recogniser (:mod:`~handyman.core.recognizers.fuzzy`, with the
common :class:`Recognizer` interface, decision rule and debouncing) and the thesis's command
algorithm (:mod:`~handyman.core.recognizers.command`), made by name with
:func:`make_recognizer`.
"""

from __future__ import annotations

from ..fuzzy.pool import PoolMap
from ..gestures import GestureLibrary
from .command import CommandRecognizer
from .fuzzy import FuzzyRecognizer, Recognition, Recognizer

__all__ = [
    "ENGINES",
    "CommandRecognizer",
    "FuzzyRecognizer",
    "Recognition",
    "Recognizer",
    "make_recognizer",
]

#: The recognisers behind the common interface: the library's FIS, and the original
#: command algorithm (thesis eq. 1), the baseline.
ENGINES: tuple[str, ...] = ("fuzzy", "command")


def make_recognizer(
    engine: str,
    library: GestureLibrary,
    *,
    debounce: int = 0,
    prepare: bool = True,
    backend: str = "auto",
    pool_map: PoolMap | None = None,
) -> Recognizer:
    """The recogniser named ``engine`` (one of :data:`ENGINES`).

    Args:
        engine: ``"fuzzy"`` or ``"command"``.
        library: the gesture library (the shipped one:
            :func:`handyman.edges.library.load_library`).
        debounce: frames a gesture must hold before it is reported (0: off).
        prepare: build every master state's engine now rather than on first use.
        backend: the fuzzy engines' path (``"auto"``, ``"numpy"``, ``"numba"``; the command
            line reads it from ``HANDYMAN_ENGINE``).
        pool_map: a ``map`` over workers for batch evaluation, or None (serial).
    """
    kinds: dict[str, type[FuzzyRecognizer] | type[CommandRecognizer]] = {
        "fuzzy": FuzzyRecognizer,
        "command": CommandRecognizer,
    }
    kind = kinds.get(engine)
    if kind is None:
        raise ValueError(f"unknown engine {engine!r}; expected one of {', '.join(ENGINES)}")
    return kind(library, debounce=debounce, prepare=prepare, backend=backend, pool_map=pool_map)
