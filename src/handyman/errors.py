"""Exceptions and warnings raised by handyman.

Every error the package raises on purpose derives from :class:`HandymanError`, so a
caller (and the CLI) can catch one type. The tree::

    HandymanError
    ├── DataFileError            a file (or text) we read is malformed; names file, line, column
    │   ├── FisFormatError       .fis text: syntax, unknown MF type, bad parameters, bad rules
    │   ├── RecordingError       glove recording CSV / NinaPro .mat
    │   ├── LibraryError         gesture library (TOML) or calibration file
    │   ├── HandFileError        robot hand file (hand.toml) or its MJCF disagrees with it
    │   └── ScenarioError        virtual-operator scenario file
    ├── FisError                 a well-formed FIS cannot do what was asked
    │   └── NoRuleFiredError     no rule fired and the caller asked for an error, not a warning
    ├── SourceURLError           a glove source URL (serial://, replay://, ...) is not understood
    ├── GloveError               the glove itself misbehaves
    │   └── GloveDisconnected    read timeout, unplug reply, closed port
    ├── CodecError               a link byte or command cannot be encoded/decoded
    ├── LinkError                transport problems (sockets, peers)
    │   └── NoListenerError      the slave's host says nothing listens there (port unreachable)
    └── OutputError              an output cannot be written (checked before work starts)

Warnings derive from :class:`HandymanWarning` (a ``UserWarning``), so they can be
silenced or escalated with the standard :mod:`warnings` filters.
"""

from __future__ import annotations

from os import PathLike

__all__ = [
    "CodecError",
    "DataFileError",
    "FisError",
    "FisFormatError",
    "FisFormatWarning",
    "GloveDisconnected",
    "GloveError",
    "HandFileError",
    "HandymanError",
    "HandymanWarning",
    "InputRangeWarning",
    "LibraryError",
    "LinkError",
    "NoListenerError",
    "NoRuleFiredError",
    "NoRuleFiredWarning",
    "OutputError",
    "RecordingError",
    "ScenarioError",
    "SourceURLError",
]


class HandymanError(Exception):
    """Base class of every error raised by handyman."""


class DataFileError(HandymanError, ValueError):
    """A file (or a text) could not be read because its content is wrong.

    Attributes:
        source: the file path, or a short description such as ``"<string>"``.
        line: 1-based line number, or None when the problem is not tied to a line.
        column: 1-based column number or a column name, or None.
        problem: what is wrong, in words.
    """

    def __init__(
        self,
        problem: str,
        *,
        source: str | PathLike[str] | None = None,
        line: int | None = None,
        column: int | str | None = None,
    ) -> None:
        self.problem = problem
        self.source = None if source is None else str(source)
        self.line = line
        self.column = column
        super().__init__(self._format())

    def _format(self) -> str:
        where = self.source or "<input>"
        if self.line is not None:
            where += f":{self.line}"
        if self.column is not None:
            where += (
                f": column {self.column}" if isinstance(self.column, str) else f":{self.column}"
            )
        return f"{where}: {self.problem}"

    @classmethod
    def read_text(
        cls, path: str | PathLike[str], *, source: str | None = None, hint: str = ""
    ) -> str:
        """The UTF-8 text of the file at ``path`` (a leading BOM is dropped).

        Raises:
            cls: the file is not UTF-8 text; the message names ``source`` (default: the
                path), the line of the first bad byte and the byte, then ``hint``.
            OSError: the file cannot be read.
        """
        with open(path, "rb") as f:
            data = f.read()
        return cls.decode(data, source=source if source is not None else str(path), hint=hint)

    @classmethod
    def decode(cls, data: bytes, *, source: str, hint: str = "") -> str:
        """``data`` as UTF-8 text (a leading BOM is dropped), read from ``source``.

        Raises:
            cls: not UTF-8; the message names ``source``, the line of the first bad byte
                and the byte, then ``hint``.
        """
        try:
            return data.decode("utf-8-sig")
        except UnicodeDecodeError as exc:
            raise cls(
                f"not UTF-8 text (byte 0x{data[exc.start]:02x}){hint}",
                source=source,
                line=data[: exc.start].count(b"\n") + 1,
            ) from None


class FisFormatError(DataFileError):
    """A ``.fis`` file (or FIS built in code) is malformed or inconsistent."""


class RecordingError(DataFileError):
    """A glove recording (CSV, NinaPro ``.mat``) is malformed."""


class LibraryError(DataFileError):
    """A gesture library or calibration file is malformed or inconsistent."""


class HandFileError(DataFileError):
    """A robot hand file (``hand.toml``) is malformed, or its MJCF does not match it."""


class ScenarioError(DataFileError):
    """A virtual-operator scenario file is malformed."""


class FisError(HandymanError):
    """A valid FIS cannot perform the requested operation."""


class NoRuleFiredError(FisError):
    """No rule fired for an output and the caller chose ``on_no_rule="error"``."""


class SourceURLError(HandymanError, ValueError):
    """A glove source URL is malformed or names an unknown scheme."""


class GloveError(HandymanError):
    """The glove (or its emulator) violated the protocol or reported an error."""


class GloveDisconnected(GloveError):
    """The glove stopped answering: read timeout, 'glove unplugged' reply, or closed port."""


class CodecError(HandymanError, ValueError):
    """A link command or byte cannot be encoded or decoded."""


class LinkError(HandymanError):
    """A transport-level problem on the master-slave link."""


class NoListenerError(LinkError):
    """A send was refused because the destination host answered "port unreachable"
    (ICMP): nothing listens at the slave's address."""


class OutputError(HandymanError):
    """An output file or folder cannot be written: it exists (without ``--force``), is a
    directory, or its folder is missing or read-only.

    Attributes:
        path: the file or folder at fault.
        problem: what is wrong, in words.
    """

    def __init__(self, problem: str, *, path: str | PathLike[str]) -> None:
        self.problem = problem
        self.path = str(path)
        super().__init__(f"{self.path}: {problem}")


class HandymanWarning(UserWarning):
    """Base class of warnings issued by handyman."""


class NoRuleFiredWarning(HandymanWarning):
    """No rule fired (or the aggregated set was empty); the output was set to mid-range."""


class FisFormatWarning(HandymanWarning):
    """A ``.fis`` file has something a reader skips (a stale key, non-zero padding)."""


class InputRangeWarning(HandymanWarning):
    """An input lay outside its variable's range; it was used unclipped, like MATLAB."""
