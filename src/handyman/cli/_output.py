"""Inputs and outputs of the CLI verbs: checked before work starts, written atomically.

One convention for every verb:

- ``-`` is standard input for an input and standard output for an output; a verb whose
  output is binary or secret refuses ``-`` with a message (:func:`check_output`'s
  ``stdout``).
- An existing output file is refused unless ``--force`` (:func:`add_force`). A device
  or a pipe (``/dev/null``, ``/dev/full``, a FIFO) is written in place: nothing is lost
  by writing to it.
- Before any work, :func:`check_output` (a file) or :func:`check_folder` (a batch output
  folder, reused only with ``--force``) make sure the output can be written: the folder
  exists, files can be created in it, the target is not a directory. So a long run never
  ends in a failed write.
- A file is written to a temporary file in its own folder and renamed over the target
  when complete (:func:`atomic_output`, :class:`AtomicPath`), so a failure (a full disk,
  an interruption) never leaves a partial file behind.
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

from ..errors import OutputError

__all__ = [
    "STDIO",
    "AtomicPath",
    "add_force",
    "atomic_output",
    "check_folder",
    "check_output",
    "read_input",
]

#: The name that means standard input (for an input) or standard output (for an output).
STDIO = "-"


def add_force(parser: Any, what: str = "the output") -> None:
    """Add ``--force``: replace an existing output (reuse an existing output folder)."""
    parser.add_argument(
        "--force", action="store_true", help=f"replace {what} if it exists (default: refuse)"
    )


def _special(path: Path) -> bool:
    """True for an existing device, pipe or socket: written in place, never replaced."""
    try:
        mode = path.stat().st_mode
    except OSError:
        return False
    return not stat.S_ISREG(mode) and not stat.S_ISDIR(mode)


def _folder(path: Path) -> Path:
    return path.parent if str(path.parent) else Path(".")


def _probe(folder: Path, target: str) -> None:
    """Create and remove a file in ``folder``: the only honest test that writing works
    (``os.access`` says yes to root on a read-only ``/sys``)."""
    if not folder.exists():
        raise OutputError(f"no such folder (for {target})", path=folder)
    if not folder.is_dir():
        raise OutputError(f"not a folder (for {target})", path=folder)
    try:
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".handyman-probe-")
    except OSError as exc:
        raise OutputError(
            f"cannot create files in this folder ({exc.strerror or exc}) (for {target})",
            path=folder,
        ) from None
    os.close(fd)
    os.unlink(probe)


def check_output(
    path: str,
    *,
    force: bool,
    option: str = "--out",
    stdout: str | None = None,
) -> None:
    """Check, before any work, that the output file ``path`` can be written.

    Args:
        path: the output, ``-`` for standard output.
        force: an existing file may be replaced.
        option: the option that named it, for messages.
        stdout: None when ``-`` and devices are allowed; else why they are not (``"the
            key is a secret"``): such an output goes only to a regular file of its own.

    Raises:
        OutputError: ``-`` or a device where it is refused, a directory, an existing file
            without ``force``, a missing folder, or a folder where no file can be created.
    """
    if path == STDIO:
        if stdout is not None:
            raise OutputError(f"not standard output: {stdout}; give a file", path=f"{option} -")
        return
    p = Path(path)
    if p.is_dir():
        raise OutputError(f"is a directory ({option} needs a file name)", path=path)
    if _special(p):
        if stdout is not None:
            raise OutputError(f"not a regular file: {stdout}; give a file", path=path)
        return
    _probe(_folder(p), f"{option} {path}")
    if p.exists() and not force:
        raise OutputError("exists; pass --force to replace it", path=path)


def check_folder(path: str, *, force: bool, option: str = "--out") -> None:
    """Check, before any work, that the batch output folder ``path`` can be written.

    A missing folder is created later (its parent must exist); an existing one that is
    not empty is reused only with ``force``.

    Raises:
        OutputError: ``path`` is a file, is a non-empty folder without ``force``, or its
            parent (or itself) is a folder where no file can be created.
    """
    if path == STDIO:
        raise OutputError("a folder is needed, not standard output", path=f"{option} -")
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise OutputError(f"exists and is not a folder ({option} needs a folder)", path=path)
    if p.is_dir():
        if not force and any(p.iterdir()):
            raise OutputError("folder exists and is not empty; pass --force to reuse it", path=path)
        _probe(p, f"{option} {path}")
    else:
        _probe(_folder(p), f"{option} {path}")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _named(exc: OSError, path: str) -> OSError:
    """``exc`` with ``path`` as its file name (a failed write() carries none)."""
    if exc.filename is not None:
        return exc
    return OSError(exc.errno, exc.strerror or os.strerror(exc.errno or errno.EIO), path)


class AtomicPath:
    """A temporary path in ``path``'s folder, renamed over ``path`` by :meth:`commit`.

    For writers that take a path. A device or pipe is written in place (``temp`` is
    ``path``). :meth:`discard` removes the temporary file. As a context manager it
    commits on success and on the exceptions in ``keep_on`` (an interrupted recording
    keeps what it has), and discards on any other.

    Args:
        path: the target.
        mode: the file's permissions (default: an ordinary file's, after the umask).
        keep_on: exception types after which the file is still committed.
    """

    def __init__(
        self,
        path: str,
        *,
        mode: int | None = None,
        keep_on: tuple[type[BaseException], ...] = (),
    ) -> None:
        self.path = path
        self.keep_on = keep_on
        target = Path(path)
        if _special(target):
            self.temp = path
            return
        fd, temp = tempfile.mkstemp(dir=_folder(target), prefix=f".{target.name}.", suffix=".part")
        os.close(fd)
        # mkstemp makes 0600; an ordinary output gets what open() would have given it.
        os.chmod(temp, 0o666 & ~_umask() if mode is None else mode)
        self.temp = temp

    def commit(self) -> None:
        """Rename the finished temporary file over the target."""
        if self.temp != self.path:
            os.replace(self.temp, self.path)
            self.temp = self.path

    def discard(self) -> None:
        """Remove the temporary file (nothing is left behind)."""
        if self.temp != self.path:
            with contextlib.suppress(OSError):
                os.unlink(self.temp)

    def __enter__(self) -> AtomicPath:
        return self

    def __exit__(self, kind: object, exc: BaseException | None, tb: object) -> None:
        if exc is None or isinstance(exc, self.keep_on):
            self.commit()
            return
        self.discard()
        if isinstance(exc, OSError):
            raise _named(exc, self.path) from None


@contextlib.contextmanager
def atomic_output(path: str, *, binary: bool = False) -> Iterator[IO[Any]]:
    """Open the output ``path`` for writing (``-``: standard output).

    A file is written to a temporary file next to it and renamed over it when the block
    ends without an exception; on an exception the temporary file is removed. Text is
    UTF-8 with ``\\n`` line ends. An ``OSError`` from the writes names ``path``.
    """
    if path == STDIO:
        stream: IO[Any] = sys.stdout.buffer if binary else sys.stdout
        try:
            yield stream
            stream.flush()
        except OSError as exc:
            raise _named(exc, "<stdout>") from None
        return
    with AtomicPath(path) as out:
        mode = "wb" if binary else "w"
        kw: dict[str, Any] = {} if binary else {"encoding": "utf-8", "newline": ""}
        with open(out.temp, mode, **kw) as f:
            yield f


def read_input(path: str) -> bytes:
    """The bytes of the input ``path`` (``-``: all of standard input)."""
    if path == STDIO:
        return sys.stdin.buffer.read()
    with open(path, "rb") as f:
        return f.read()
