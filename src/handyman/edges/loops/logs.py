"""The loops' JSON-lines logs (``docs/protocol.md``, "Logs") and the helpers that format
their values.
"""

from __future__ import annotations

import json
import sys
from typing import IO, TYPE_CHECKING, Any

from ...core.vocabulary import Dof, Mode, TaskPosition

if TYPE_CHECKING:
    pass


class JsonLog:
    """A JSON-lines log file (``"-"``: standard output; None: no log), flushed per line."""

    def __init__(self, path: str | None) -> None:
        self._own = path not in (None, "-")
        self._file: IO[str] | None
        if path is None:
            self._file = None
        elif path == "-":
            self._file = sys.stdout
        else:
            self._file = open(path, "w", encoding="utf-8")  # noqa: SIM115  (closed in close())

    def write(self, event: dict[str, Any]) -> None:
        """Append one event."""
        if self._file is not None:
            self._file.write(json.dumps(event, separators=(", ", ": ")) + "\n")
            self._file.flush()

    def close(self) -> None:
        """Close the file (not standard output)."""
        if self._file is not None and self._own:
            self._file.close()
        self._file = None


def _mode(mode: Mode | None) -> str | None:
    return None if mode is None else mode.value


def _dof(dof: Dof | None) -> str | None:
    return None if dof is None else dof.value


def _task(task: TaskPosition) -> dict[str, float]:
    return task.as_dict()


def _t(t: float) -> float:
    return round(t, 6)
