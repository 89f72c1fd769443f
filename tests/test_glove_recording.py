"""Recording CSV files: round trip, the golden example, and every bad-file error."""

from pathlib import Path

import numpy as np
import pytest

from handyman.core.frame import GloveFrame
from handyman.core.sensors import SENSORS_18, SENSORS_22
from handyman.edges.glove.recording import (
    Recording,
    RecordingWriter,
    read_recording,
    write_recording,
)
from handyman.errors import RecordingError

DATA = Path(__file__).parent / "data"
T_RESOLUTION = 5e-7  # s: t is written with 6 decimals


def make_recording(n=40, sensors=22, labels=True, button=True, seed=0):
    rng = np.random.default_rng(seed)
    t = np.round(np.arange(n) / 90.0, 6)
    raw = rng.integers(0, 256, (n, sensors)).astype(np.uint8)
    lab = (
        np.array([["standby", "XT", "transition", ""][i % 4] for i in range(n)]) if labels else None
    )
    btn = (np.arange(n) % 3 == 0) if button else None
    return Recording(t, raw, 90.0, lab, btn, {"source": "sim://XT"})


@pytest.mark.parametrize("sensors", [22, 18])
@pytest.mark.parametrize(("labels", "button"), [(True, True), (False, False), (True, False)])
def test_round_trip(tmp_path, sensors, labels, button):
    rec = make_recording(sensors=sensors, labels=labels, button=button)
    path = tmp_path / "r.csv"
    write_recording(path, rec)
    back = read_recording(path)
    assert back.sensors == sensors
    assert back.sensor_names == (SENSORS_22 if sensors == 22 else SENSORS_18)
    np.testing.assert_allclose(back.t, rec.t, atol=T_RESOLUTION, rtol=0)
    np.testing.assert_array_equal(back.raw, rec.raw)
    assert back.rate == pytest.approx(90.0)
    assert back.meta["source"] == "sim://XT"
    if labels:
        assert back.labels.tolist() == rec.labels.tolist()
        assert back.frame(3).label is None  # an empty label is no label
    else:
        assert back.labels is None
    if button:
        assert back.button.tolist() == rec.button.tolist()
    else:
        assert back.button is None
    write_recording(tmp_path / "again.csv", back)
    assert (tmp_path / "again.csv").read_text() == path.read_text()


def test_golden_file_reads_as_documented():
    rec = read_recording(DATA / "recording-small.csv")
    assert len(rec) == 3 and rec.sensors == 22
    assert rec.meta == {"source": "sim://XT?seed=1", "rate": "90"}
    assert rec.t.tolist() == [0.0, 0.011111, 0.022222]
    assert rec.raw[0, 0] == 76 and rec.raw[2, 21] == 128
    assert rec.labels.tolist() == ["standby", "standby", "transition"]
    assert rec.button.tolist() == [False, False, True]
    frame = rec.frame(2)
    assert frame == GloveFrame(0.022222, rec.raw[2], button=True, label="transition")


def test_writer_streams_frames(tmp_path):
    path = tmp_path / "w.csv"
    with RecordingWriter(path, 18, label=True) as w:
        w.write(GloveFrame(0.5, np.full(18, 9), label="grasp3"))
        with pytest.raises(ValueError, match="22 sensors"):
            w.write(GloveFrame(0.6, np.full(22, 9)))
    rec = read_recording(path)
    assert rec.raw.shape == (1, 18) and rec.labels.tolist() == ["grasp3"]


def test_from_frames_keeps_labels_and_rate():
    frames = [GloveFrame(i / 50, np.full(22, i + 1), label="XR") for i in range(5)]
    rec = Recording.from_frames(frames)
    assert rec.rate == pytest.approx(50.0)
    assert list(rec.frames()) == frames


HEADER = "t," + ",".join(SENSORS_22)
ROW = "0.000000," + ",".join(["100"] * 22)


def bad(tmp_path, text):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(RecordingError) as exc:
        read_recording(path)
    return exc.value


@pytest.mark.parametrize(
    ("text", "line", "column", "problem"),
    [
        ("", None, None, "no header"),
        ("# only a comment\n", None, None, "no header"),
        ("time," + ",".join(SENSORS_22) + "\n", 1, 1, "first column must be 't'"),
        ("t," + ",".join(SENSORS_22[:-1]) + "\n", 1, 23, "missing sensor column 'WristYaw'"),
        (
            "t," + ",".join((*SENSORS_22[:5], "Foo", *SENSORS_22[6:])) + "\n",
            1,
            7,
            "unknown column 'Foo'",
        ),
        ("t," + ",".join(SENSORS_22[1:] + SENSORS_22[:1]) + "\n", 1, 2, "out of order"),
        (HEADER + ",extra\n", 1, 24, "unknown column 'extra'"),
        (HEADER + ",label,label\n", 1, 25, "duplicate column 'label'"),
        (HEADER + "\n" + ROW + ",1\n", 2, None, "expected 23 fields"),
        (HEADER + "\n" + ROW + "\n" + ",".join(["0.1"] + ["5"] * 21) + "\n", 3, None, "got 22"),
        (HEADER + "\n" + ROW.replace("0.000000", "zero") + "\n", 2, "t", "'zero' is not a number"),
        (HEADER + "\n" + ROW.replace("0.000000", "nan") + "\n", 2, "t", "not finite"),
        (
            HEADER + "\n" + ROW + "\n" + ROW.replace("100", "x", 1) + "\n",
            3,
            "ThumbRotate",
            "'x' is not a number",
        ),
        (HEADER + "\n" + ROW[:-3] + "256\n", 2, "WristYaw", "256 outside the 8-bit range"),
        (HEADER + "\n" + ROW[:-3] + "-1\n", 2, "WristYaw", "-1 outside"),
        (HEADER + "\n" + ROW[:-3] + "12.5\n", 2, "WristYaw", "not an integer count"),
        (
            HEADER + "\n" + ROW.replace("0.000000", "1.0") + "\n" + ROW + "\n",
            3,
            "t",
            "time goes backwards",
        ),
        (HEADER + ",button\n" + ROW + ",2\n", 2, "button", "button must be 0 or 1"),
    ],
)
def test_bad_files_name_file_line_and_column(tmp_path, text, line, column, problem):
    err = bad(tmp_path, text)
    assert err.source == str(tmp_path / "bad.csv")
    assert (err.line, err.column) == (line, column)
    assert problem in err.problem
    assert str(err).startswith(str(tmp_path / "bad.csv"))


def test_line_numbers_count_comments_and_blank_lines(tmp_path):
    text = "# source: x\n# rate: 90\n" + HEADER + "\n" + ROW + "\n\n" + ROW[:-3] + "999\n"
    err = bad(tmp_path, text)
    assert (err.line, err.column) == (6, "WristYaw")


def test_blank_lines_are_the_only_thing_skipped(tmp_path):
    path = tmp_path / "ok.csv"
    path.write_text(HEADER + "\n" + ROW + "\n\n" + ROW + "\n")
    assert len(read_recording(path)) == 2
