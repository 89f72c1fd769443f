"""Gesture library files: the shipped library, reading a library file, writing one.

The parse and the text are :mod:`handyman.core.gestures` (:func:`loads_library`,
:func:`dumps_library`); this module only reads and writes the files. Whoever needs the
shipped library asks for it here (``load_library()``): nothing in the core loads it on
its own.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Sequence
from importlib import resources
from os import PathLike, fspath
from pathlib import Path

from ..core.fuzzy.fisfile import dumps_fis
from ..core.gestures.model import GestureLibrary
from ..core.gestures.tomlfile import dumps_library, loads_library
from ..errors import LibraryError

__all__ = ["default_library_path", "load_library", "save_library"]


def default_library_path() -> str:
    """Path of the shipped library, ``handyman/data/gestures/handyman.toml``."""
    return str(resources.files("handyman") / "data" / "gestures" / "handyman.toml")


def load_library(path: str | PathLike[str] | None = None) -> GestureLibrary:
    """Load a gesture library from a TOML file (default: the shipped library).

    Loading the same unchanged file again returns the same (immutable) library, so the
    FIS and engines it has built are reused.

    Raises:
        LibraryError: the file is not valid TOML or breaks the schema; the message names
            the file, the line and the field.
        OSError: the file cannot be read.
    """
    p = default_library_path() if path is None else fspath(path)
    st = os.stat(p)
    return _load_cached(os.path.realpath(p), p, st.st_mtime_ns, st.st_size)


@functools.lru_cache(maxsize=16)
def _load_cached(real: str, shown: str, mtime_ns: int, size: int) -> GestureLibrary:
    # Keyed on the file's modification time and size: an edited file is read again.
    return loads_library(LibraryError.read_text(real, source=shown), source=shown)


def save_library(
    lib: GestureLibrary, path: str | PathLike[str], *, header: Sequence[str] = ()
) -> Path:
    """Write ``lib`` as TOML to ``path`` and its generated FIS next to it (same name,
    ``.fis``); returns the ``.fis`` path. Both texts are made before either file is
    opened, and a write that fails removes the files it created.

    Raises:
        OSError: a file could not be written (no file it created is left behind).
    """
    p = Path(path)
    fis_path = p.with_suffix(".fis")
    texts = ((p, dumps_library(lib, header=header)), (fis_path, dumps_fis(lib.fis())))
    created: list[Path] = []
    try:
        for target, text in texts:
            new = not target.exists()
            with open(target, "w", encoding="utf-8", newline="\n") as f:
                if new:
                    created.append(target)
                f.write(text)
    except OSError:
        for target in created:
            target.unlink(missing_ok=True)
        raise
    return fis_path
