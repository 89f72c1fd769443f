"""TOML text → a document, with a parse error as one of the project's file errors.

The gesture library, hand files and scenarios are TOML; each reader turns a syntax error
into its own :class:`~handyman.errors.DataFileError` naming the file, line and column.
Pure: text in, a dict out.
"""

from __future__ import annotations

import re
import tomllib
from typing import Any

from ..errors import DataFileError

__all__ = ["parse_toml"]

_AT = re.compile(r"\s*\(at line (\d+), column (\d+)\)")


def parse_toml(text: str, *, source: str, error: type[DataFileError]) -> dict[str, Any]:
    """The TOML document in ``text``.

    Raises:
        error: the text is not valid TOML (``invalid TOML: …``, with the line and column
            of the problem when the parser gives them).
    """
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        m = _AT.search(str(exc))
        raise error(
            f"invalid TOML: {_AT.sub('', str(exc))}",
            source=source,
            line=int(m.group(1)) if m else None,
            column=int(m.group(2)) if m else None,
        ) from None
