"""Property-based fuzzing of every parser: bad input raises only the documented error.

Each parser gets (a) random text or bytes and (b) mutations of a valid file: byte flips,
line deletions and duplications, truncation, numbers swapped for NaN/inf/huge/negative
values. The only exception allowed is the parser's ``DataFileError`` subclass (the one its
docstring names), and its message must name the source; a line number, when given, must
lie within the input. The byte-stream parsers (CyberGlove frames, emulator commands, link
words) must not raise at all.

``HANDYMAN_FUZZ_EXAMPLES`` sets the examples per test (default 60, a few seconds for the
file); ``HANDYMAN_FUZZ_EXAMPLES=20000`` is the long run.
"""

import io
import os
import re
import struct
import warnings
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from _helpers import key_file
from handyman.core.frame import GloveFrame
from handyman.core.fuzzy.fisfile import load_fis, loads_fis
from handyman.core.gestures import loads_library
from handyman.core.link.codec import InvalidWord, StateWord, ValueWord, decode
from handyman.core.slave import SlaveMachine
from handyman.edges.glove.emulator import EmulatorCore, Faults
from handyman.edges.glove.protocol import (
    FrameLayout,
    FrameParser,
    GloveUnplugged,
    Sample,
    SampleError,
)
from handyman.edges.glove.recording import read_recording
from handyman.edges.library import default_library_path
from handyman.errors import (
    FisFormatError,
    HandymanWarning,
    LibraryError,
    RecordingError,
    ScenarioError,
)
from handyman.sim.scenarios import load_scenario, loads_scenario

EXAMPLES = int(os.environ.get("HANDYMAN_FUZZ_EXAMPLES", "60"))
FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
DATA = Path(__file__).parent / "data"
PKG = Path(__file__).parent.parent / "src" / "handyman" / "data"

VALID_FIS = [p.read_text(encoding="utf-8") for p in sorted((DATA / "fis").glob("*.fis"))]
VALID_FIS.append((PKG / "fis" / "handyman.fis").read_text(encoding="utf-8"))
VALID_LIBRARIES = [
    p.read_text(encoding="utf-8") for p in sorted((DATA / "gestures").glob("*.toml"))
]
VALID_LIBRARIES.append(Path(default_library_path()).read_text(encoding="utf-8"))
VALID_SCENARIOS = [
    p.read_text(encoding="utf-8") for p in sorted((PKG / "scenarios").glob("*.toml"))
]
VALID_RECORDING = (DATA / "recording-small.csv").read_text(encoding="utf-8")

NUMBER = re.compile(r"(?<![\w.])-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")
SWAPS = ["NaN", "nan", "inf", "-inf", "1e309", "-1", "0", "-0", "1e300", "255", "256",
         "99999999999999999999", "-1e-320", "", "1.5", "true", '"x"', "[]"]  # fmt: skip

# -- mutations ---------------------------------------------------------------------------


@st.composite
def mutated_text(draw, valid: list[str]) -> str:
    """A valid file with 1..4 random edits."""
    text = draw(st.sampled_from(valid))
    for _ in range(draw(st.integers(1, 4))):
        lines = text.splitlines(keepends=True) or [""]
        op = draw(st.sampled_from(["delete", "duplicate", "truncate", "swap", "insert", "char"]))
        i = draw(st.integers(0, len(lines) - 1))
        if op == "delete":
            del lines[i]
        elif op == "duplicate":
            lines.insert(i, lines[i])
        elif op == "truncate":
            text = text[: draw(st.integers(0, len(text)))]
            continue
        elif op == "swap":
            numbers = list(NUMBER.finditer(text))
            if numbers:
                m = draw(st.sampled_from(numbers))
                text = text[: m.start()] + draw(st.sampled_from(SWAPS)) + text[m.end() :]
            continue
        elif op == "insert":
            lines.insert(i, draw(st.text(max_size=40)) + "\n")
        else:
            line = lines[i]
            j = draw(st.integers(0, len(line)))
            lines[i] = line[:j] + draw(st.characters()) + line[j + 1 :]
        text = "".join(lines)
    return text


@st.composite
def mutated_bytes(draw, valid: list[str]) -> bytes:
    """Text mutations, then 0..4 byte flips (which may break the UTF-8)."""
    data = bytearray(draw(mutated_text(valid)).encode("utf-8", "surrogatepass"))
    for _ in range(draw(st.integers(0, 4))):
        if data:
            data[draw(st.integers(0, len(data) - 1))] ^= 1 << draw(st.integers(0, 7))
    return bytes(data)


def any_text(valid: list[str]):
    return st.one_of(st.text(max_size=400), mutated_text(valid))


def any_bytes(valid: list[str]):
    return st.one_of(st.binary(max_size=400), mutated_bytes(valid))


# -- the check ---------------------------------------------------------------------------


def lines_in(text: str | bytes) -> int:
    """Lines as an editor counts them: ended by \\n, \\r\\n or \\r."""
    if isinstance(text, bytes):
        text = text.decode("utf-8", errors="replace")
    return len(io.StringIO(text, newline="").readlines()) or 1


def parses_or_raises(parse, error: type, source: str, text: str | bytes | None) -> None:
    """``parse()`` returns, or raises ``error`` naming ``source`` and, for a text
    (``text`` not None), a line that exists."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", HandymanWarning)  # warnings are allowed
            parse()
    except error as exc:
        assert str(exc).startswith(source), f"message does not name the source: {exc}"
        if exc.line is not None and text is not None:
            assert 1 <= exc.line <= lines_in(text) + 1, f"line {exc.line} not in the input"


# -- .fis --------------------------------------------------------------------------------


@FUZZ
@given(text=any_text(VALID_FIS))
def test_fis_text(text):
    parses_or_raises(lambda: loads_fis(text, source="fuzz.fis"), FisFormatError, "fuzz.fis", text)


@FUZZ
@given(data=any_bytes(VALID_FIS))
def test_fis_file(tmp_path, data):
    path = tmp_path / "fuzz.fis"
    path.write_bytes(data)
    parses_or_raises(lambda: load_fis(path), FisFormatError, str(path), data)


# -- gesture libraries -------------------------------------------------------------------


@FUZZ
@given(text=any_text(VALID_LIBRARIES))
def test_library_text(text):
    parses_or_raises(lambda: loads_library(text, source="lib.toml"), LibraryError, "lib.toml", text)


def _user_library() -> str:
    """A calibration's output file: a user library as ``handyman calibrate`` writes it."""
    from handyman.apps.calibration import dumps_library
    from handyman.edges.library import load_library

    return dumps_library(load_library(), header=["user library (fuzzing seed)"])


VALID_USER_LIBRARIES = [_user_library()]


@FUZZ
@given(text=any_text(VALID_USER_LIBRARIES))
def test_user_library_text(text):
    parses_or_raises(lambda: loads_library(text, source="me.toml"), LibraryError, "me.toml", text)


@FUZZ
@given(data=any_bytes(VALID_USER_LIBRARIES))
def test_user_library_file(tmp_path, data):
    from handyman.edges.library import load_library

    path = tmp_path / f"user-{hash(data) & 0xFFFFFFFF:08x}.toml"  # a new file: no cache hit
    path.write_bytes(data)
    try:
        parses_or_raises(lambda: load_library(path), LibraryError, str(path), data)
    finally:
        path.unlink()


@FUZZ
@given(data=any_bytes(VALID_USER_LIBRARIES))
def test_user_library_checked_against_the_base(tmp_path, data):
    """``handyman calibrate --check`` / ``load_user_library``: parsing, then the check that
    the user library fits the base one (same gestures, sane sets)."""
    from handyman.apps.calibration import load_user_library
    from handyman.edges.library import load_library

    path = tmp_path / "me.toml"
    path.write_bytes(data)
    base = load_library()
    parses_or_raises(lambda: load_user_library(path, base), LibraryError, str(path), data)


# -- link key and replay-state files -----------------------------------------------------


@FUZZ
@given(
    data=st.one_of(
        st.binary(max_size=80),
        st.text("0123456789abcdefABCDEF \n\t", max_size=80).map(str.encode),
    )
)
def test_link_key_file(tmp_path, data):
    from handyman.edges.net.auth import MIN_KEY_BYTES, load_key
    from handyman.errors import DataFileError

    path = key_file(tmp_path / "link.key", data)
    try:
        key = load_key(str(path))
    except DataFileError as exc:
        assert str(exc).startswith(str(path))
    else:
        assert len(key) >= MIN_KEY_BYTES


@FUZZ
@given(data=st.one_of(st.binary(max_size=40), st.integers(-5, 2**70).map(lambda n: b"%d\n" % n)))
def test_link_replay_state_file(tmp_path, data):
    from handyman.edges.net.auth import ReplayState
    from handyman.errors import DataFileError

    path = tmp_path / "replay"
    path.write_bytes(data)
    try:
        value = ReplayState(path).load()
    except DataFileError as exc:
        assert str(exc).startswith(str(path))
    else:
        assert value is not None and 0 <= value < 2**64


# -- scenarios ---------------------------------------------------------------------------


@FUZZ
@given(text=any_text(VALID_SCENARIOS))
def test_scenario_text(text):
    parses_or_raises(
        lambda: loads_scenario(text, name="fuzz", source="s.toml"), ScenarioError, "s.toml", text
    )


@FUZZ
@given(data=any_bytes(VALID_SCENARIOS))
def test_scenario_file(tmp_path, data):
    path = tmp_path / "fuzz.toml"
    path.write_bytes(data)
    parses_or_raises(lambda: load_scenario(path), ScenarioError, str(path), data)


# -- recordings --------------------------------------------------------------------------


@FUZZ
@given(data=any_bytes([VALID_RECORDING]))
def test_recording_file(tmp_path, data):
    path = tmp_path / "fuzz.csv"
    path.write_bytes(data)
    parses_or_raises(lambda: read_recording(path), RecordingError, str(path), data)


# -- NinaPro .mat ------------------------------------------------------------------------


def _valid_mat(compress: bool = False) -> bytes:
    sio = pytest.importorskip("scipy.io")
    rng = np.random.default_rng(0)
    buf = io.BytesIO()
    sio.savemat(
        buf,
        {
            "glove": rng.uniform(0, 255, (12, 22)),
            "restimulus": rng.integers(0, 3, (12, 1)),
            "subject": np.array([[1]]),
            "exercise": np.array([[2]]),
        },
        do_compression=compress,
    )
    return buf.getvalue()


@st.composite
def mat_bytes(draw) -> bytes:
    data = bytearray(_valid_mat(draw(st.booleans())))
    op = draw(st.sampled_from(["flip", "truncate", "random", "splice"]))
    if op == "random":
        return draw(st.binary(max_size=600))
    if op == "truncate":
        return bytes(data[: draw(st.integers(0, len(data)))])
    if op == "splice":
        i = draw(st.integers(0, len(data)))
        return bytes(data[:i] + draw(st.binary(min_size=1, max_size=32)) + data[i:])
    for _ in range(draw(st.integers(1, 8))):
        data[draw(st.integers(0, len(data) - 1))] ^= 1 << draw(st.integers(0, 7))
    return bytes(data)


@FUZZ
@given(data=mat_bytes())
def test_ninapro_file(tmp_path, data):
    from handyman.edges.glove.ninapro import load_ninapro

    path = tmp_path / "fuzz.mat"
    path.write_bytes(data)
    parses_or_raises(lambda: load_ninapro(path), RecordingError, str(path), None)


def test_valid_mat_reads(tmp_path):
    """The fuzzer's seed file is valid, so its mutations start from a real file."""
    from handyman.edges.glove.ninapro import load_ninapro

    for compress in (False, True):
        path = tmp_path / f"seed-{compress}.mat"
        path.write_bytes(_valid_mat(compress))
        assert load_ninapro(path).raw.shape == (11, 22)


def _matrix(data: bytes, name: bytes) -> list[int]:
    """Offsets of the element tags inside the top-level (uncompressed) array ``name``."""
    pos = 128
    while pos < len(data):
        nbytes = struct.unpack_from("<I", data, pos + 4)[0]
        tags, p = [], pos + 8
        while p < pos + 8 + nbytes:
            word, size = struct.unpack_from("<II", data, p)
            tags.append(p)
            p += 8 if word >> 16 else 8 + size + (-size % 8)
        small = struct.unpack_from("<I", data, tags[2])[0] >> 16  # a name of <= 4 bytes
        start = tags[2] + (4 if small else 8)
        if data[start : start + len(name)] == name:
            return tags  # flags, dims, name, data...
        pos += 8 + nbytes + (-nbytes % 8)
    raise AssertionError(f"no array {name!r}")


def _patched_mat(tmp_path, name: bytes, element: int, offset: int, value: int, extra=None):
    sio = pytest.importorskip("scipy.io")
    buf = io.BytesIO()
    sio.savemat(buf, {"glove": np.ones((4, 22)), "restimulus": np.zeros((4, 1)), **(extra or {})})
    data = bytearray(buf.getvalue())
    struct.pack_into("<I", data, _matrix(bytes(data), name)[element] + offset, value)
    path = tmp_path / "patched.mat"
    path.write_bytes(data)
    return path


@pytest.mark.parametrize(
    ("name", "element", "offset", "value", "problem"),
    [
        (b"glove", 3, 0, 8, "reserved data type 8"),  # scipy: SIGSEGV (NULL dtype)
        (b"subject", 2, 4, 23, "has 0 data parts"),  # a name swallowing the data part
        (b"c", 1, 8, 0x2000000C, "does not hold its (536870924, 2) arrays"),  # GBs, seconds
    ],
)
def test_damaged_mat_files_found_by_fuzzing(tmp_path, name, element, offset, value, problem):
    """Inputs the fuzzers found: scipy.io.loadmat crashed the interpreter or allocated
    gigabytes on them; load_ninapro rejects them before scipy reads a byte."""
    from handyman.edges.glove.ninapro import load_ninapro

    extra = {"c": np.array([np.arange(2)], dtype=object), "subject": np.array([[1]])}
    path = _patched_mat(tmp_path, name, element, offset, value, extra)
    with pytest.raises(RecordingError, match=re.escape(problem)) as err:
        load_ninapro(path)
    assert str(err.value).startswith(f"{path}: not a readable MATLAB file")


def test_text_files_found_by_fuzzing(tmp_path):
    """The other inputs the fuzzers found, each now the documented error."""
    path = tmp_path / "bad.csv"
    path.write_bytes(VALID_RECORDING.encode()[:300] + b"\n\x80\n")
    with pytest.raises(RecordingError, match=r"bad\.csv:5: not UTF-8 text \(byte 0x80\)"):
        read_recording(path)
    path.write_bytes(b"\x0b\x0b\x00")  # str.splitlines saw three lines here
    with pytest.raises(RecordingError, match=r"bad\.csv:1:1: first column must be 't'"):
        read_recording(path)
    text = (
        VALID_LIBRARIES[-1]
        .replace("[library]", "# \u2028\u2028\n[library]")
        .replace('output = "ManipulationType"', "output = 1")
    )
    with pytest.raises(LibraryError) as err:
        loads_library(text, source="lib.toml")
    assert err.value.line == 1 + text.split("\n").index("output = 1")
    path = tmp_path / "bad.toml"
    path.write_bytes(b"# ok\n\xff")
    with pytest.raises(ScenarioError, match=r"bad\.toml:2: not UTF-8 text \(byte 0xff\)"):
        load_scenario(path)
    huge = "1" + "0" * 400  # a TOML integer no float holds
    text = VALID_LIBRARIES[-1].replace("545.0]", f"{huge}]")
    with pytest.raises(LibraryError, match=r"lib\.toml:\d+: library\.output_range: must be finite"):
        loads_library(text, source="lib.toml")
    path = tmp_path / "short.mat"
    path.write_bytes(b"MATLAB 5.0 MAT-file ")  # scipy: IndexError
    from handyman.edges.glove.ninapro import load_ninapro

    with pytest.raises(RecordingError, match="IndexError"):
        load_ninapro(path)


# -- byte streams: the CyberGlove frame parser, the emulator's command parser ------------

LAYOUTS = st.builds(
    FrameLayout,
    sensors=st.sampled_from([22, 18, 1]),
    mode=st.sampled_from(["stream", "poll"]),
    status=st.booleans(),
    timestamp=st.booleans(),
)


def frame_like_stream(layout: FrameLayout):
    """Random bytes rich in lead bytes, 0x00 and 'e' pairs: what a noisy line looks like."""
    piece = st.one_of(
        st.binary(max_size=layout.size + 4),
        st.just(bytes([layout.lead])),
        st.sampled_from([b"\x00", b"es\x00", b"eg\x00", b"e", bytes([layout.lead]) + b"e"]),
    )
    return st.lists(piece, max_size=40).map(b"".join)


@FUZZ
@given(data=st.data(), layout=LAYOUTS)
def test_frame_parser_never_raises(data, layout):
    stream = data.draw(frame_like_stream(layout))
    cuts = sorted(data.draw(st.lists(st.integers(0, len(stream)), max_size=6)))
    parser = FrameParser(layout)
    events = []
    for a, b in zip([0, *cuts], [*cuts, len(stream)], strict=True):
        events += parser.feed(stream[a:b])
    assert all(isinstance(e, Sample | SampleError | GloveUnplugged) for e in events)
    for e in events:
        if isinstance(e, Sample):
            assert len(e.values) == layout.sensors and 0 not in e.values
    # Chunking does not matter: one feed of the whole stream gives the same events.
    assert FrameParser(layout).feed(stream) == events
    assert parser.pending <= len(stream)


@FUZZ
@given(commands=st.binary(max_size=200))
def test_emulator_command_parser_never_raises(commands):
    core = EmulatorCore([GloveFrame(0.0, np.full(22, 100))] * 3)
    out = core.receive(commands)
    assert isinstance(out, bytes)


@FUZZ
@given(
    spec=st.one_of(
        st.text(max_size=60),
        st.lists(
            st.tuples(
                st.sampled_from([f.name.replace("_", "-") for f in fields(Faults)]),
                st.sampled_from(SWAPS),
            ),
            max_size=4,
        ).map(lambda kv: ",".join(f"{k}={v}" for k, v in kv)),
    )
)
def test_emulator_fault_spec(spec):
    """``handyman glove emulate --faults`` raises ValueError only (the CLI reports it)."""
    try:
        Faults.parse(spec)
    except ValueError as exc:
        assert "fault" in str(exc)


# -- the link codec ----------------------------------------------------------------------


def test_every_link_byte_decodes():
    words = [decode(b) for b in range(256)]
    assert all(isinstance(w, StateWord | ValueWord | InvalidWord) for w in words)


@FUZZ
@given(datagrams=st.lists(st.binary(max_size=4), max_size=60))
def test_slave_takes_any_datagrams(datagrams):
    machine = SlaveMachine()
    for i, d in enumerate(datagrams):
        target = machine.receive(d, ("127.0.0.1", 5000 + i % 2), i / 90)
        assert target == machine.target
    s = machine.stats
    assert s.received + s.unknown_peer == len(datagrams)
    assert s.invalid <= s.received
