"""User libraries: check that one still fits its base library, and load one from a file
with that check (errors name the file, the line and the field).
"""

from __future__ import annotations

from collections.abc import Mapping
from os import PathLike, fspath

from ...core.features import ANGLE_INPUTS
from ...core.gestures import GestureLibrary, field_line, loads_library
from ...errors import LibraryError

__all__ = ["check_user_library", "load_user_library"]


def check_user_library(
    user: GestureLibrary, base: GestureLibrary, *, text: str | None = None
) -> None:
    """Check that a user library still fits ``base``: the same inputs and labels, output,
    gestures (codes, kinds, states, postures, motions, still joints), and every set inside its
    variable's range. ``text`` (the user library's TOML) locates the line.

    Raises:
        LibraryError: naming the user library's file, the line and the field.
    """

    def fail(path: str, problem: str) -> LibraryError:
        line = None
        if text is not None:
            # "gestures" has no header of its own: point at the first gesture's.
            at = f"gestures.{user.names[0]}" if path == "gestures" else path
            line = field_line(text, at)
        return LibraryError(f"{path}: {problem}", source=user.source, line=line)

    what = f"the base library ({base.source})"
    for vb, vu in zip(base.inputs, user.inputs, strict=True):
        table = "angles.sets" if vb.name in ANGLE_INPUTS else "rates.sets"
        where = f"{table}.{vb.name}" if vb.name in ANGLE_INPUTS else table
        lb, lu = [m.name for m in vb.mfs], [m.name for m in vu.mfs]
        if lb != lu:
            raise fail(where, f"labels {', '.join(lu)} differ from {what}: {', '.join(lb)}")
        if vb.range != vu.range:
            rng = "angles.range" if vb.name in ANGLE_INPUTS else "rates.range"
            raise fail(rng, f"range {list(vu.range)} differs from {what}: {list(vb.range)}")
        lo, hi = vu.range
        for mf in vu.mfs:
            if mf.params[0] < lo or mf.params[-1] > hi:
                at = f"{where}.{mf.name}" if vb.name in ANGLE_INPUTS else f"{table}.{mf.name}"
                raise fail(
                    at,
                    f"set [{', '.join(f'{v:g}' for v in mf.params)}] reaches outside the "
                    f"range [{lo:g}, {hi:g}]",
                )
    for name in base.names:
        if name not in user.gestures:
            raise fail("gestures", f"gesture {name!r} of {what} is missing")
    for name, gu in user.gestures.items():
        gb = base.gestures.get(name)
        if gb is None:
            raise fail(f"gestures.{name}", f"{what} has no gesture {name!r}")
        for attr in ("code", "kind", "admissible", "posture", "motion", "still"):
            if getattr(gu, attr) != getattr(gb, attr):
                raise fail(
                    f"gestures.{name}.{attr}",
                    f"{_show(getattr(gu, attr))} differs from {what}: {_show(getattr(gb, attr))}",
                )
    if user.names != base.names:
        raise fail("gestures", f"gestures are in another order than in {what}")
    if user.output != base.output:  # built from the gestures' codes: checked after them
        raise fail("library.output", f"the output variable differs from {what}")


def _show(value: object) -> str:
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k}: {'/'.join(v)}" for k, v in value.items()) + "}"
    if isinstance(value, tuple):
        return "[" + ", ".join(map(str, value)) + "]"
    return str(value)


def load_user_library(path: str | PathLike[str], base: GestureLibrary) -> GestureLibrary:
    """Load a user library and check it against ``base`` (:func:`check_user_library`).

    Raises:
        LibraryError: the file is not a valid library, or does not fit ``base``; the
            message names the file, the line and the field.
    """
    shown = fspath(path)
    text = LibraryError.read_text(shown)
    user = loads_library(text, source=shown)
    check_user_library(user, base, text=text)
    return user
