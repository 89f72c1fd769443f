"""NinaPro recordings (MATLAB ``.mat``, read with scipy) as glove recordings.

A NinaPro DB1 file holds ``glove``, a T × 22 matrix of raw CyberGlove II counts in wire
order at 100 Hz, and per-row labels ``stimulus``, ``restimulus``, ``repetition`` and
``rerepetition`` (T × 1). :func:`load_ninapro` resamples to the glove rate (90 Hz by
default) by **sample-and-hold**: output frame k, at t = k / rate, takes the last input row
at or before t (row ⌊t · 100 Hz⌋). That keeps every value a count the glove really sent
and keeps labels aligned with their rows; it is also what the NinaPro stream already is
(about half its rows repeat the previous one, a lower-rate glove held at 100 Hz), so no
interpolation invents motion the glove did not measure.

Labels are the chosen column's integers as text (``"0"`` = rest in ``restimulus``).
NinaPro's files are not part of this package; tests write small synthetic ones.
"""

from __future__ import annotations

import io
import math
import struct
import zlib
from os import PathLike
from typing import Any

import numpy as np

from ...core.sensors import SENSORS_22
from ...errors import HandymanError, RecordingError
from .recording import Recording

__all__ = ["NINAPRO_RATE", "load_ninapro"]

NINAPRO_RATE = 100.0  # Hz, the rate of every NinaPro DB1 matrix
LABEL_KEYS = ("restimulus", "stimulus", "rerepetition", "repetition")


# MAT-file v5 data types (MATLAB's "MAT-File Format", table 1-1); the codes in between
# are reserved. scipy's reader indexes a table with the code unchecked, so a damaged file
# with a reserved code crashes the interpreter instead of raising.
_MI_TYPES = frozenset({1, 2, 3, 4, 5, 6, 7, 9, 12, 13, 14, 15, 16, 17, 18})
_MI_INT8, _MI_INT32, _MI_UINT32, _MI_MATRIX, _MI_COMPRESSED = 1, 5, 6, 14, 15
_MI_UTF = frozenset({16, 17, 18})  # UTF-8/16/32 text: bytes need not match characters
_MX_STRUCT, _MX_CHAR = 2, 4
# Bytes per element of the numeric types.
_MI_SIZES = {1: 1, 2: 1, 3: 2, 4: 2, 5: 4, 6: 4, 7: 4, 9: 8, 12: 8, 13: 8}
_NUMERIC_CLASSES = frozenset({_MX_CHAR, *range(6, 16)})  # char, double .. uint64
_CONTAINER_CLASSES = frozenset({1, 2})  # cell, struct: their arrays are checked in turn
# object, sparse, function, opaque: laid out otherwise; scipy checks their parts itself.
_OTHER_CLASSES = frozenset({3, 5, 16, 17})
_V5, _V73 = 0x0100, 0x0200  # the header's version word
_MAX_ELEMENTS = 1 << 31  # elements in one array: far beyond any recording
_MAX_INFLATED = 1 << 28  # bytes one compressed variable may inflate to (a bomb beyond)


def _check_mat5(data: bytes, path: str | PathLike[str]) -> None:
    """Walk a v5 MAT file's tagged elements and reject what scipy would trip over:
    reserved type codes, sizes past the enclosing element, negative or absurd dims."""
    if len(data) < 128 or data[126:128] not in (b"IM", b"MI"):
        return  # not v5 (v4, or not a MAT file): scipy's checks apply
    order = "<" if data[126:128] == b"IM" else ">"
    version = struct.unpack_from(order + "H", data, 124)[0]
    if version == _V73:
        raise RecordingError(
            "MATLAB v7.3 (HDF5) file: save it with -v7 (scipy reads MAT files up to v7)",
            source=path,
        )
    if version != _V5:
        return  # an unknown version: scipy names it

    def bad(problem: str) -> RecordingError:
        return RecordingError(f"not a readable MATLAB file ({problem})", source=path)

    def walk(buf: bytes, start: int, end: int, depth: int, parts: list[Any] | None) -> None:
        """The elements in buf[start:end]; appends (type, bytes, body) to ``parts``."""
        if depth > 32:
            raise bad("elements nested too deeply")
        pos = start
        while pos < end:
            if end - pos < 8:
                raise bad(f"{end - pos} stray bytes at the end of an element")
            word, second = struct.unpack_from(order + "II", buf, pos)
            if word >> 16:  # small element: type and size share the first word
                mdtype, nbytes, body, size = word & 0xFFFF, word >> 16, pos + 4, 8
                if nbytes > 4:
                    raise bad(f"small element of {nbytes} bytes at byte {pos}")
            else:
                mdtype, nbytes, body = word, second, pos + 8
                size = 8 + nbytes + (-nbytes % 8 if mdtype != _MI_COMPRESSED else 0)
            if mdtype not in _MI_TYPES:
                raise bad(f"reserved data type {mdtype} at byte {pos}")
            if body + nbytes > end:
                raise bad(f"element at byte {pos} runs past its end")
            if parts is not None:
                parts.append((mdtype, nbytes, body))
            if mdtype == _MI_COMPRESSED:
                inflater = zlib.decompressobj()
                try:
                    inner = inflater.decompress(buf[body : body + nbytes], _MAX_INFLATED)
                except zlib.error as exc:
                    raise bad(f"compressed element at byte {pos}: {exc}") from None
                if inflater.unconsumed_tail:
                    raise bad(f"compressed element at byte {pos} inflates past {_MAX_INFLATED}")
                walk(inner, 0, len(inner), depth + 1, None)
            elif mdtype == _MI_MATRIX:
                array(buf, body, body + nbytes, depth + 1)
            pos += size

    def array(buf: bytes, start: int, end: int, depth: int) -> None:
        """An miMATRIX body: flags, dims, name, then (numeric, char) the data parts."""
        if start == end:
            return  # an empty array
        parts: list[tuple[int, int, int]] = []  # (type, bytes, body offset) per element
        walk(buf, start, end, depth, parts)
        if len(parts) < 3 or parts[0][0] != _MI_UINT32 or parts[0][1] != 8:
            raise bad(f"array at byte {start} lacks its flags, dims or name")
        flags = struct.unpack_from(order + "I", buf, parts[0][2])[0]
        cls = flags & 0xFF
        if cls in _OTHER_CLASSES:
            return  # their parts (and, for opaque, the lack of dims) are scipy's to check
        mdtype, nbytes, body = parts[1]
        if mdtype != _MI_INT32 or nbytes % 4 or nbytes < 8:
            raise bad(f"array dimensions at byte {body} are not int32")
        dims = struct.unpack_from(f"{order}{nbytes // 4}i", buf, body)
        if any(d < 0 for d in dims) or math.prod(dims) >= _MAX_ELEMENTS:
            raise bad(f"array dimensions {dims} at byte {body}")
        if cls in _NUMERIC_CLASSES:
            want = 5 if flags & 0x800 else 4  # the imaginary part follows the real one
            if len(parts) != want:
                raise bad(f"array at byte {start} has {len(parts) - 3} data parts")
            for mdtype, nbytes, body in parts[3:]:
                if cls == _MX_CHAR and mdtype in _MI_UTF:
                    continue  # n characters take 1..4 code units each
                item = _MI_SIZES.get(mdtype)
                if item is None or nbytes != math.prod(dims) * item:
                    raise bad(f"array data at byte {body} does not fit dims {dims}")
        elif cls in _CONTAINER_CLASSES:
            # scipy sizes the container from dims before it reads the children.
            children, fields = parts[3:], 1
            if cls == _MX_STRUCT:
                if len(parts) < 5 or parts[3][:2] != (_MI_INT32, 4) or parts[4][0] != _MI_INT8:
                    raise bad(f"struct at byte {start} lacks its field names")
                width = struct.unpack_from(order + "i", buf, parts[3][2])[0]
                if width <= 0 or parts[4][1] % width:
                    raise bad(f"struct at byte {start}: field names of width {width}")
                children, fields = parts[5:], parts[4][1] // width
            if len(children) != fields * math.prod(dims) or any(
                c[0] != _MI_MATRIX for c in children
            ):
                raise bad(f"container at byte {start} does not hold its {dims} arrays")
        else:
            raise bad(f"array class {cls} at byte {start} is not supported")

    walk(data, 128, len(data), 0, None)


def _loadmat(path: str | PathLike[str]) -> dict[str, Any]:
    try:
        from scipy.io import loadmat
        from scipy.io.matlab import MatReadError
    except ImportError:
        raise HandymanError("ninapro:// needs scipy: pip install 'handyman[ninapro]'") from None
    try:
        with open(path, "rb") as f:
            data = f.read()
        _check_mat5(data, path)
        return dict(loadmat(io.BytesIO(data)))
    except (FileNotFoundError, RecordingError):
        raise
    except (MatReadError, OSError, NotImplementedError) as exc:
        raise RecordingError(f"not a readable MATLAB file ({exc})", source=path) from None
    except Exception as exc:  # scipy's reader fails on damaged bytes with any error
        raise RecordingError(
            f"not a readable MATLAB file ({type(exc).__name__}: {exc})", source=path
        ) from None


def load_ninapro(
    path: str | PathLike[str], *, rate: float = 90.0, label: str = "restimulus"
) -> Recording:
    """Read a NinaPro ``.mat`` file and resample its glove data to ``rate``.

    Args:
        path: the ``.mat`` file.
        rate: output frame rate, Hz (sample-and-hold from 100 Hz, see the module docstring).
        label: the label column: restimulus (default), stimulus, rerepetition or repetition.

    Returns:
        A 22-sensor :class:`Recording` with labels; ``meta`` holds the subject, exercise
        and source rate when the file gives them.

    Raises:
        RecordingError: the file is not a readable MATLAB file (damaged bytes are checked
            before scipy reads them), lacks ``glove`` or the label column, they have the
            wrong shape, or a glove value is not a finite count in 0..255 (names row and
            sensor).
    """
    if label not in LABEL_KEYS:
        raise ValueError(f"label must be one of {', '.join(LABEL_KEYS)}, got {label!r}")
    if not rate > 0:
        raise ValueError(f"rate must be positive, got {rate}")
    mat = _loadmat(path)
    glove = mat.get("glove")
    if glove is None:
        raise RecordingError(
            "no 'glove' matrix (is this a NinaPro file?)", source=path, column="glove"
        )
    glove = np.asarray(glove)
    if glove.ndim != 2 or glove.shape[1] != len(SENSORS_22):
        raise RecordingError(
            f"'glove' must be T x 22, got {' x '.join(map(str, glove.shape))}",
            source=path,
            column="glove",
        )
    if not np.issubdtype(glove.dtype, np.number) or np.issubdtype(glove.dtype, np.complexfloating):
        raise RecordingError(
            f"'glove' holds {glove.dtype}, not real numbers", source=path, column="glove"
        )
    values = glove.astype(np.float64)
    bad = ~np.isfinite(values) | (values < 0) | (values > 255)
    if bad.any():
        row, col = (int(i) for i in np.argwhere(bad)[0])
        raise RecordingError(
            f"glove value {values[row, col]!r} is not a count in 0..255",
            source=path,
            line=row + 1,
            column=SENSORS_22[col],
        )
    labels_in = mat.get(label)
    if labels_in is None:
        raise RecordingError(f"no '{label}' column", source=path, column=label)
    labels_in = np.asarray(labels_in).reshape(-1) if np.size(labels_in) == glove.shape[0] else None
    if labels_in is None:
        raise RecordingError(
            f"'{label}' must have one entry per glove row ({glove.shape[0]})",
            source=path,
            column=label,
        )
    n_in = glove.shape[0]
    duration = n_in / NINAPRO_RATE
    n_out = int(np.ceil(duration * rate - 1e-9))
    t = np.arange(n_out, dtype=np.float64) / rate  # (n_out,)
    rows = np.minimum(np.floor(t * NINAPRO_RATE + 1e-9).astype(np.intp), n_in - 1)
    raw = np.rint(values[rows]).astype(np.uint8)  # (n_out, 22)
    labels = np.array([str(int(v)) for v in labels_in[rows]], dtype=str)
    meta = {"source rate": f"{NINAPRO_RATE:g}", "resampling": "sample-and-hold"}
    for key in ("subject", "exercise"):
        if key in mat and np.size(mat[key]) == 1:
            meta[key] = str(int(np.asarray(mat[key]).reshape(-1)[0]))
    return Recording(t, raw, rate, labels, None, meta, str(path))
