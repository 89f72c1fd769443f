"""Glove recordings: the in-memory :class:`Recording` and its CSV file format.

The format (``docs/recording-format.md`` is the reference)::

    # source: sim://XT?seed=1          optional "# key: value" lines before the header
    # rate: 90
    t,ThumbRotate,ThumbMCP,...,WristYaw[,button][,label]
    0.000000,171,160,...,128,0,standby

``t`` is in seconds and never decreases; the sensor columns are the 22 (or 18) sensor
names in wire order, holding raw integer counts 0..255; ``button`` (0/1) and ``label``
(text, empty for none) are optional, in either order. Every problem raises
:class:`~handyman.errors.RecordingError` naming the file, the line and the column;
nothing is skipped except blank lines.
"""

from __future__ import annotations

import csv
import io
import math
import sys
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, TYPE_CHECKING

import numpy as np

from ...core.frame import GloveFrame
from ...core.sensors import SENSORS_18, SENSORS_22, sensor_names
from ...errors import RecordingError
from .._closing import Closing

if TYPE_CHECKING:
    from os import PathLike

    from numpy.typing import NDArray

__all__ = [
    "DEFAULT_RATE",
    "Recording",
    "RecordingWriter",
    "read_recording",
    "write_recording",
]

DEFAULT_RATE = 90.0  # Hz, the thesis's glove rate; used when a file gives no other hint
_OPTIONAL = ("button", "label")


@dataclass(frozen=True, eq=False)
class Recording:
    """Frames held as arrays.

    Attributes:
        t: (n,) float64 seconds, non-decreasing.
        raw: (n, k) uint8 counts, k = 22 or 18, wire order.
        rate: nominal frame rate in Hz.
        labels: (n,) str ground-truth labels ("" = none), or None when unlabelled.
        button: (n,) bool wrist-button states, or None when unknown.
        meta: free-form ``key: value`` metadata (the file's comment lines).
        source: where the recording came from (a path), or None.
    """

    t: NDArray[np.float64]
    raw: NDArray[np.uint8]
    rate: float = DEFAULT_RATE
    labels: NDArray[np.str_] | None = None
    button: NDArray[np.bool_] | None = None
    meta: Mapping[str, str] = field(default_factory=dict)
    source: str | None = None

    def __post_init__(self) -> None:
        n = self.t.shape[0]
        if self.t.ndim != 1 or self.raw.ndim != 2 or self.raw.shape[0] != n:
            raise ValueError(f"t (n,) and raw (n, k) disagree: {self.t.shape}, {self.raw.shape}")
        sensor_names(self.raw.shape[1])  # 18 or 22, else ValueError
        for name in ("labels", "button"):
            arr = getattr(self, name)
            if arr is not None and arr.shape != (n,):
                raise ValueError(f"{name} must have shape ({n},), got {arr.shape}")

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def sensors(self) -> int:
        """Sensors per frame (22 or 18)."""
        return int(self.raw.shape[1])

    @property
    def sensor_names(self) -> tuple[str, ...]:
        """Sensor names in column order."""
        return sensor_names(self.sensors)

    def frame(self, i: int) -> GloveFrame:
        """Frame ``i`` as a :class:`GloveFrame`."""
        label = None if self.labels is None or not self.labels[i] else str(self.labels[i])
        button = None if self.button is None else bool(self.button[i])
        return GloveFrame(float(self.t[i]), self.raw[i], button=button, label=label)

    def frames(self) -> Iterator[GloveFrame]:
        """All frames in order."""
        return (self.frame(i) for i in range(len(self)))

    @classmethod
    def from_frames(
        cls,
        frames: Iterable[GloveFrame],
        *,
        rate: float | None = None,
        meta: Mapping[str, str] | None = None,
    ) -> Recording:
        """Collect frames (all of one sensor count) into a recording.

        Labels and button states are kept when any frame has them. ``rate`` defaults to
        the one implied by the median frame interval.
        """
        items = list(frames)
        if not items:
            raise ValueError("no frames to make a recording from")
        k = items[0].sensors
        if any(f.sensors != k for f in items):
            raise ValueError("frames mix 18- and 22-sensor values")
        t = np.array([f.t for f in items], dtype=np.float64)
        raw = np.stack([f.values for f in items]).astype(np.uint8)
        labels = None
        if any(f.label is not None for f in items):
            labels = np.array([f.label or "" for f in items], dtype=str)
        button = None
        if any(f.button is not None for f in items):
            button = np.array([bool(f.button) for f in items], dtype=bool)
        return cls(
            t, raw, rate if rate is not None else _rate_of(t), labels, button, dict(meta or {})
        )


def _rate_of(t: NDArray[np.float64], hint: str | None = None) -> float:
    """A rate from a ``rate`` metadata value, else the median interval, else the default."""
    if hint is not None:
        try:
            value = float(hint)
        except ValueError:
            value = math.nan
        if math.isfinite(value) and value > 0:
            return value
    if t.shape[0] >= 2:
        dt = float(np.median(np.diff(t)))
        if dt > 0:
            return 1.0 / dt
    return DEFAULT_RATE


def _header(sensors: int, button: bool, label: bool) -> list[str]:
    cols = ["t", *sensor_names(sensors)]
    if button:
        cols.append("button")
    if label:
        cols.append("label")
    return cols


def _meta_lines(meta: Mapping[str, str]) -> str:
    lines = []
    for key, value in meta.items():
        if ":" in key or "\n" in key or "\n" in str(value):
            raise ValueError(f"metadata {key!r}: keys may not hold ':' and nothing a newline")
        lines.append(f"# {key}: {value}\n")
    return "".join(lines)


class RecordingWriter(Closing):
    """Writes frames to a recording CSV as they arrive (a crash keeps what was written).

    Args:
        path: the file to create (overwritten if it exists).
        sensors: 22 or 18.
        button: write a ``button`` column.
        label: write a ``label`` column.
        meta: ``key: value`` comment lines written before the header.
        stream: write here (e.g. standard output) instead of creating ``path``, which
            then only names it; the stream is flushed, not closed, by :meth:`close`.
    """

    def __init__(
        self,
        path: str | PathLike[str],
        sensors: int,
        *,
        button: bool = False,
        label: bool = False,
        meta: Mapping[str, str] | None = None,
        stream: IO[str] | None = None,
    ) -> None:
        self.path = Path(path)
        self.sensors = sensors
        self._button = button
        self._label = label
        self.count = 0
        header = _header(sensors, button, label)  # validates sensors before creating a file
        self._own = stream is None
        self._file: IO[str] = (
            open(self.path, "w", newline="", encoding="utf-8")  # noqa: SIM115  (close())
            if stream is None
            else stream
        )
        self._file.write(_meta_lines(meta or {}))
        self._csv = csv.writer(self._file, lineterminator="\n")
        self._csv.writerow(header)

    def write(self, frame: GloveFrame) -> None:
        """Append one frame (its sensor count must match the file's)."""
        if frame.sensors != self.sensors:
            raise ValueError(f"frame has {frame.sensors} sensors, the file {self.sensors}")
        row: list[object] = [f"{frame.t:.6f}", *frame.values.tolist()]
        if self._button:
            row.append(int(bool(frame.button)))
        if self._label:
            row.append(frame.label or "")
        self._csv.writerow(row)
        self.count += 1

    def close(self) -> None:
        """Flush and close the file (flush only a caller's stream)."""
        if self._own:
            self._file.close()
        else:
            self._file.flush()


def write_recording(path: str | PathLike[str], recording: Recording) -> None:
    """Write ``recording`` as CSV; ``t`` keeps 1 µs resolution (6 decimals)."""
    meta = dict(recording.meta)
    meta.setdefault("rate", f"{recording.rate:g}")
    with RecordingWriter(
        path,
        recording.sensors,
        button=recording.button is not None,
        label=recording.labels is not None,
        meta=meta,
    ) as writer:
        for frame in recording.frames():
            writer.write(frame)


def read_recording(path: str | PathLike[str]) -> Recording:
    """Read a recording CSV (``"-"``: standard input, named ``<stdin>`` in messages).

    Raises:
        RecordingError: naming file, line and column, for text that is not UTF-8, a
            missing or unknown column, a row with the wrong number of fields, a
            non-numeric cell, a count that is not an integer in 0..255, a button that is
            not 0/1, or time going backwards.
        FileNotFoundError: the file does not exist.
    """
    src = str(path)
    if src == "-":  # standard input, as every CLI input
        src = "<stdin>"
        text = RecordingError.decode(sys.stdin.buffer.read(), source=src)
    else:
        text = RecordingError.read_text(path)
    # Lines end at \n, \r\n or \r only, as editors count them (str.splitlines also
    # breaks at \v, \f, \x1c.. and U+2028, which would skew the line numbers).
    lines = io.StringIO(text, newline="").readlines()
    meta: dict[str, str] = {}
    first = 0
    while first < len(lines) and (lines[first].startswith("#") or not lines[first].strip()):
        body = lines[first][1:].strip()
        if ":" in body:
            key, value = body.split(":", 1)
            meta[key.strip()] = value.strip()
        first += 1
    if first == len(lines):
        raise RecordingError("no header line (expected 't,<sensor names>')", source=src)
    reader = csv.reader(lines[first:])
    header = next(reader)
    header_line = first + 1
    columns = _check_header(header, src, header_line)
    k = sum(1 for c in columns if c not in ("t", *_OPTIONAL))
    names = tuple(columns[1 : 1 + k])

    ts: list[float] = []
    rows: list[list[int]] = []
    labels: list[str] = []
    buttons: list[bool] = []
    has_label = "label" in columns
    has_button = "button" in columns
    i_label = columns.index("label") if has_label else -1
    i_button = columns.index("button") if has_button else -1
    last_t = -math.inf
    for fields in reader:
        line = first + reader.line_num
        if not fields:
            continue  # blank line
        if len(fields) != len(columns):
            raise RecordingError(
                f"expected {len(columns)} fields ({','.join(columns[:2])},...), got {len(fields)}",
                source=src,
                line=line,
            )
        t = _parse_time(fields[0], src, line)
        if t < last_t:
            raise RecordingError(
                f"time goes backwards ({t:g} s after {last_t:g} s)",
                source=src,
                line=line,
                column="t",
            )
        last_t = t
        ts.append(t)
        rows.append([_parse_count(fields[1 + j], src, line, names[j]) for j in range(k)])
        if has_button:
            cell = fields[i_button].strip()
            if cell not in ("0", "1"):
                raise RecordingError(
                    f"button must be 0 or 1, got {cell!r}", source=src, line=line, column="button"
                )
            buttons.append(cell == "1")
        if has_label:
            labels.append(fields[i_label])
    t_arr = np.array(ts, dtype=np.float64)
    raw = np.array(rows, dtype=np.uint8).reshape(len(rows), k)
    return Recording(
        t_arr,
        raw,
        _rate_of(t_arr, meta.get("rate")),
        np.array(labels, dtype=str) if has_label else None,
        np.array(buttons, dtype=bool) if has_button else None,
        meta,
        src,
    )


def _check_header(header: list[str], src: str, line: int) -> list[str]:
    cols = [c.strip() for c in header]
    if not cols or cols[0] != "t":
        raise RecordingError(
            f"first column must be 't', got {cols[0] if cols else ''!r}",
            source=src,
            line=line,
            column=1,
        )
    sensor_cols = [c for c in cols[1:] if c not in _OPTIONAL]
    names = SENSORS_18 if len(sensor_cols) <= len(SENSORS_18) else SENSORS_22
    for j, name in enumerate(names):
        got = cols[1 + j] if 1 + j < len(cols) else None
        if got != name:
            if got is None or got in _OPTIONAL:
                problem = f"missing sensor column {name!r}"
            elif got in SENSORS_22:
                problem = f"sensor column {got!r} out of order, expected {name!r}"
            else:
                problem = f"unknown column {got!r}, expected sensor {name!r}"
            raise RecordingError(
                f"{problem} (a header is t, then the 22 or 18 sensors in wire order)",
                source=src,
                line=line,
                column=2 + j,
            )
    rest = cols[1 + len(names) :]
    seen: set[str] = set()
    for j, name in enumerate(rest):
        col = 2 + len(names) + j
        if name not in _OPTIONAL:
            raise RecordingError(
                f"unknown column {name!r} (after the sensors only button and label may follow)",
                source=src,
                line=line,
                column=col,
            )
        if name in seen:
            raise RecordingError(f"duplicate column {name!r}", source=src, line=line, column=col)
        seen.add(name)
    return cols


def _parse_time(cell: str, src: str, line: int) -> float:
    try:
        t = float(cell)
    except ValueError:
        raise RecordingError(
            f"time {cell!r} is not a number", source=src, line=line, column="t"
        ) from None
    if not math.isfinite(t):
        raise RecordingError(f"time {cell!r} is not finite", source=src, line=line, column="t")
    return t


def _parse_count(cell: str, src: str, line: int, column: str) -> int:
    try:
        value = int(cell)
    except ValueError:
        try:
            float(cell)
        except ValueError:
            problem = f"value {cell!r} is not a number"
        else:
            problem = f"value {cell!r} is not an integer count"
        raise RecordingError(problem, source=src, line=line, column=column) from None
    if not 0 <= value <= 255:
        raise RecordingError(
            f"value {value} outside the 8-bit range 0..255", source=src, line=line, column=column
        )
    return value
