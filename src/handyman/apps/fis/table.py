"""The CSV tables of ``handyman fis eval``: input rows in, output rows out.

The input CSV has a header row of input names (any order, matched by name the way a user
types them: blanks around and repeated inside a name, and letter case, do not matter
unless two inputs differ only in them) and one frame per row; the output CSV has a header
row of output names and one row per input row, each value written with ``repr`` so it
reads back to the same float.
"""

from __future__ import annotations

import csv
import io
import math
import unicodedata
from collections.abc import Iterable, Sequence
from typing import IO, TYPE_CHECKING

import numpy as np

from ...errors import DataFileError

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = ["parse_inputs", "write_outputs"]


def parse_inputs(data: bytes, names: Sequence[str], path: str) -> NDArray[np.float64]:
    """An input CSV's bytes as an (n_rows, len(names)) array, columns in ``names`` order.

    ``path`` names the file in messages.

    Raises:
        DataFileError: text that is not UTF-8, missing or unknown columns, a row of the
            wrong length, or a cell that is not a finite number (names the file, line
            and column).
    """
    text = DataFileError.decode(data, source=path, hint=": expected a CSV file")
    if "\0" in text:
        line = text[: text.index("\0")].count("\n") + 1
        raise DataFileError("a NUL byte: binary data, not a CSV file", source=path, line=line)
    reader = csv.reader(io.StringIO(text, newline=""))
    header = next(reader, None)
    if header is None:
        raise DataFileError("empty file: expected a header row of input names", source=path)
    columns = _match_columns(header, names, path)  # {input index: column}
    header = [h.strip() for h in header]
    missing = [n for i, n in enumerate(names) if i not in columns]
    unknown = [h for j, h in enumerate(header) if j not in columns.values()]
    if missing or unknown:
        parts = []
        if missing:
            parts.append(f"missing input columns {missing}")
        if unknown:
            parts.append(f"unknown columns {unknown}")
        raise DataFileError(
            "; ".join(parts) + f" (the FIS inputs are {list(names)})", source=path, line=1
        )
    order = [columns[i] for i in range(len(names))]
    rows: list[list[float]] = []
    for row in reader:
        if not row or (len(row) == 1 and not row[0].strip()):
            continue
        line = reader.line_num
        if len(row) != len(header):
            raise DataFileError(
                f"expected {len(header)} cells, got {len(row)}", source=path, line=line
            )
        rows.append([_cell(row[j], path, line, header[j]) for j in order])
    return np.array(rows, dtype=np.float64).reshape(len(rows), len(names))


def _typed(name: str) -> str:
    """A name as a user would type it: no blanks around, single blanks inside, any case."""
    return " ".join(unicodedata.normalize("NFC", name).split()).casefold()


def _match_columns(header: Sequence[str], names: Sequence[str], path: str) -> dict[int, int]:
    """{input index: header column} for the header cells that name an input.

    A cell names the input it equals exactly, or else the one input it equals as typed
    (:func:`_typed`); so ``User`` supplies an input a MATLAB file names ``'User '``. Where
    two inputs differ only in blanks or case, only the exact name is taken.

    Raises:
        DataFileError: two cells name the same input, or a cell names several inputs.
    """
    typed: dict[str, list[int]] = {}
    for i, name in enumerate(names):
        typed.setdefault(_typed(name), []).append(i)
    columns: dict[int, int] = {}
    for j, cell in enumerate(header):
        exact = [i for i, name in enumerate(names) if name == cell or name == cell.strip()]
        candidates = exact or typed.get(_typed(cell), [])
        if len(candidates) > 1:
            alike = [names[i] for i in candidates]
            raise DataFileError(
                f"column {cell.strip()!r} could be any of the inputs {alike}, which differ "
                "only in blanks or letter case; write the name exactly as in the FIS",
                source=path,
                line=1,
            )
        if not candidates:
            continue
        i = candidates[0]
        if i in columns:
            cells = sorted({header[columns[i]].strip(), cell.strip()})
            both = "" if len(cells) == 1 else f" (both name the input {names[i]!r})"
            raise DataFileError(f"duplicate columns {cells}{both}", source=path, line=1)
        columns[i] = j
    return columns


def _cell(text: str, path: str, line: int, column: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise DataFileError(
            f"{text.strip()!r} is not a finite number", source=path, line=line, column=column
        )
    return value


def write_outputs(f: IO[str], names: Sequence[str], Y: Iterable[Sequence[float]]) -> None:
    """Write a header of ``names`` then one row per entry of ``Y`` (``repr`` floats)."""
    writer = csv.writer(f, lineterminator="\n")
    writer.writerow(names)
    for row in Y:
        writer.writerow([repr(float(v)) for v in row])
