"""Hand folders: the shipped hands, reading a hand file, the MJCF files it names.

A hand is a folder holding its MJCF and a ``hand.toml`` (``docs/hand-file.md``); the
shipped ones are under ``handyman/data/hands/``. The parse is
:func:`handyman.core.hand.spec.loads_hand` (text in, values out); this module only finds
and reads the files.
"""

from __future__ import annotations

from importlib import resources
from os import PathLike, fspath
from pathlib import Path

from ..core.hand.default import DEFAULT_HAND_NAME, default_hand, provide_default_hand
from ..core.hand.spec import HandSpec, loads_hand
from ..errors import HandFileError

__all__ = ["HAND_FILE", "hand_folder", "load_hand", "mjcf_path", "scene_path", "shipped_hands"]

#: The hand file's name inside a hand folder.
HAND_FILE = "hand.toml"


def _shipped_root() -> Path:
    return Path(str(resources.files("handyman").joinpath("data", "hands")))


def shipped_hands() -> tuple[str, ...]:
    """Names of the shipped hands (folders with a hand file), sorted."""
    root = _shipped_root()
    return tuple(sorted(p.name for p in root.iterdir() if (p / HAND_FILE).is_file()))


def _hand_file(name_or_path: str | PathLike[str]) -> Path:
    """The hand file of a shipped hand's name, a hand folder or a hand file."""
    text = fspath(name_or_path)
    if text in shipped_hands():
        return _shipped_root() / text / HAND_FILE
    path = Path(text)
    if path.is_dir():
        path = path / HAND_FILE
    if not path.is_file():
        known = ", ".join(shipped_hands())
        raise HandFileError(
            f"no hand file here (a hand is a shipped name: {known}; a folder with a "
            f"{HAND_FILE}; or a {HAND_FILE})",
            source=text,
        )
    return path


def load_hand(name_or_path: str | PathLike[str] | None = None) -> HandSpec:
    """Load a hand: a shipped hand's name, a hand folder or its hand file (default:
    :func:`~handyman.core.hand.default.default_hand`, the shipped ``hand15``, read once).
    The spec's ``source`` is the hand file's path, so its MJCF files are found next to it
    (:func:`mjcf_path`, :func:`scene_path`).

    Raises:
        HandFileError: no such hand, or the hand file is malformed; the message names the
            file, the line and the field.
        OSError: the file cannot be read.
    """
    if name_or_path is None:
        return default_hand()
    path = _hand_file(name_or_path)
    return loads_hand(HandFileError.read_text(path), source=str(path))


# Core reads no files: the default hand it falls back to is the shipped one, read here.
provide_default_hand(lambda: load_hand(DEFAULT_HAND_NAME))


def hand_folder(hand: HandSpec) -> Path:
    """The folder of a loaded hand's files.

    Raises:
        HandFileError: the spec was not read from a file.
    """
    path = Path(hand.source)
    if not path.is_file():
        raise HandFileError("the hand was not read from a file; its MJCF cannot be found",
                            source=hand.source)  # fmt: skip
    return path.parent


def mjcf_path(hand: HandSpec) -> Path:
    """The hand's MJCF (the hand alone)."""
    return hand_folder(hand) / hand.mjcf


def scene_path(hand: HandSpec) -> Path:
    """The hand's scene (the hand, a table, its objects and their carriers, cameras)."""
    return hand_folder(hand) / hand.scene
