"""NinaPro import on small synthetic ``.mat`` files written here (no NinaPro data)."""

import numpy as np
import pytest

sio = pytest.importorskip("scipy.io", reason="NinaPro import needs scipy (extra 'ninapro')")

from handyman.edges.glove import open_glove  # noqa: E402
from handyman.edges.glove.ninapro import load_ninapro  # noqa: E402
from handyman.errors import RecordingError  # noqa: E402

ROWS = 300  # 3 s at 100 Hz


def write_mat(path, **overrides):
    rng = np.random.default_rng(1)
    glove = rng.integers(1, 230, (ROWS, 22)).astype(np.float64)
    glove[1::2] = glove[::2]  # NinaPro repeats rows: a lower-rate glove held at 100 Hz
    stimulus = (np.arange(ROWS) // 50 % 3).astype(np.uint8).reshape(-1, 1)
    data = {
        "glove": glove,
        "stimulus": stimulus,
        "restimulus": np.roll(stimulus, 3),
        "repetition": (np.arange(ROWS) // 100).astype(np.uint8).reshape(-1, 1),
        "rerepetition": (np.arange(ROWS) // 100).astype(np.uint8).reshape(-1, 1),
        "subject": np.array([[7]]),
        "exercise": np.array([[1]]),
    }
    data.update(overrides)
    data = {k: v for k, v in data.items() if v is not None}
    sio.savemat(path, data)
    return glove, data


def test_resampled_by_sample_and_hold(tmp_path):
    path = tmp_path / "S7_A1_E1.mat"
    glove, data = write_mat(path)
    rec = load_ninapro(path)
    assert rec.sensors == 22 and rec.rate == 90.0
    assert len(rec) == 270  # 3 s at 90 Hz
    np.testing.assert_allclose(np.diff(rec.t), 1 / 90, rtol=0, atol=1e-12)
    rows = np.floor(rec.t * 100 + 1e-9).astype(int)  # last 100 Hz row at or before t
    np.testing.assert_array_equal(rec.raw, glove[rows].astype(np.uint8))
    assert rec.labels.tolist() == [str(int(v)) for v in data["restimulus"].ravel()[rows]]
    assert rec.meta["subject"] == "7" and rec.meta["exercise"] == "1"


def test_other_label_column_and_rate(tmp_path):
    path = tmp_path / "s.mat"
    _, data = write_mat(path)
    rec = load_ninapro(path, rate=50.0, label="repetition")
    assert len(rec) == 150
    assert rec.labels[-1] == "2"
    with open_glove(f"ninapro://{path}?speed=0&label=stimulus") as src:
        frames = list(src)
    assert len(frames) == 270 and frames[0].label == str(int(data["stimulus"][0, 0]))


@pytest.mark.parametrize(
    ("overrides", "column", "line", "problem"),
    [
        ({"glove": None}, "glove", None, "no 'glove' matrix"),
        ({"glove": np.ones((ROWS, 10))}, "glove", None, "must be T x 22"),
        ({"restimulus": None}, "restimulus", None, "no 'restimulus' column"),
        ({"restimulus": np.zeros((10, 1))}, "restimulus", None, "one entry per glove row"),
    ],
)
def test_bad_files(tmp_path, overrides, column, line, problem):
    path = tmp_path / "bad.mat"
    write_mat(path, **overrides)
    with pytest.raises(RecordingError) as exc:
        load_ninapro(path)
    assert (exc.value.column, exc.value.line) == (column, line)
    assert problem in exc.value.problem and exc.value.source == str(path)


def test_value_out_of_range_names_row_and_sensor(tmp_path):
    path = tmp_path / "bad.mat"
    glove = np.full((ROWS, 22), 100.0)
    glove[41, 5] = 300.0
    write_mat(path, glove=glove)
    with pytest.raises(RecordingError) as exc:
        load_ninapro(path)
    assert (exc.value.line, exc.value.column) == (42, "IndexPIP")


def test_not_a_mat_file(tmp_path):
    path = tmp_path / "x.mat"
    path.write_bytes(b"this is not MATLAB")
    with pytest.raises(RecordingError, match="not a readable MATLAB file"):
        load_ninapro(path)


def test_sparse_and_non_ascii_variables_read(tmp_path):
    """Extra variables scipy reads (a sparse matrix, text stored as UTF-8) do not stop
    the import: the structural check leaves sparse arrays and UTF-8 text to scipy."""
    sparse = pytest.importorskip("scipy.sparse")
    path = tmp_path / "extra.mat"
    glove, _ = write_mat(path, note="Proband Jürgen, Übung 1", mask=sparse.csc_matrix(np.eye(3)))
    rec = load_ninapro(path)
    rows = np.floor(rec.t * 100 + 1e-9).astype(int)
    np.testing.assert_array_equal(rec.raw, glove[rows].astype(np.uint8))


def test_v73_file_named_as_such(tmp_path):
    path = tmp_path / "v73.mat"
    header = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Jan  1 00:00:00 2024 HDF5"
    path.write_bytes(header.ljust(116, b" ") + bytes(8) + b"\x00\x02IM" + b"\x89HDF\r\n\x1a\n")
    with pytest.raises(RecordingError, match=r"MATLAB v7\.3 \(HDF5\) file: save it with -v7"):
        load_ninapro(path)
