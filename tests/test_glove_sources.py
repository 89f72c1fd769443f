"""``open_glove``: URL parsing and errors, replay pacing, the ``sim://`` source, frames."""

import numpy as np
import pytest

from handyman.edges.glove import GloveFrame, GloveSource, Recording, open_glove, write_recording
from handyman.errors import SourceURLError
from handyman.sim.scenarios import builtin_scenarios

PACE_TOL = 1e-9  # s: the fake clock is exact


class FakeClock:
    """A clock that only moves when slept on; records the sleeps."""

    def __init__(self):
        self.t = 100.0
        self.sleeps = []

    def now(self):
        return self.t

    def sleep(self, seconds):
        if seconds > 0:
            self.sleeps.append(seconds)
            self.t += seconds


@pytest.fixture
def rec_path(tmp_path):
    t = np.array([0.0, 0.1, 0.2, 0.5, 0.5, 1.0])
    raw = np.tile(np.arange(1, 23, dtype=np.uint8), (6, 1))
    path = tmp_path / "r.csv"
    write_recording(path, Recording(t, raw, 10.0, np.array(["a"] * 6), None))
    return path


@pytest.mark.parametrize(("speed", "factor"), [("1.0", 1.0), ("2", 0.5), ("0.5", 2.0)])
def test_replay_paces_on_recorded_time(rec_path, speed, factor):
    clock = FakeClock()
    with open_glove(f"replay://{rec_path}?speed={speed}", clock=clock) as src:
        released = []
        for frame in src:
            released.append(clock.now() - 100.0)
            assert frame.label == "a"
    np.testing.assert_allclose(
        released, np.array([0, 0.1, 0.2, 0.5, 0.5, 1.0]) * factor, atol=PACE_TOL
    )


def test_replay_speed_zero_and_unpaced_never_sleep(rec_path):
    for url, paced in ((f"replay://{rec_path}?speed=0", True), (f"replay://{rec_path}", False)):
        clock = FakeClock()
        with open_glove(url, clock=clock, paced=paced) as src:
            assert len(list(src)) == 6
        assert clock.sleeps == []


def test_source_protocol(rec_path):
    src = open_glove(f"replay://{rec_path}?speed=0")
    assert isinstance(src, GloveSource)
    assert (src.sensors, src.rate) == (22, 10.0)
    assert iter(src) is src
    next(src)
    assert src.stats.frames == 1
    src.close()
    assert src.closed
    with pytest.raises(StopIteration):
        next(src)
    assert "replay://" in repr(src)


def test_relative_replay_path(rec_path, monkeypatch):
    monkeypatch.chdir(rec_path.parent)
    with open_glove("replay://r.csv?speed=0") as src:
        assert len(list(src)) == 6


def test_sim_source_frames_carry_labels():
    with open_glove("sim://XT?seed=1&subject=2&mode=3") as src:
        assert (src.sensors, src.rate) == (22, 90.0)
        frames = list(src)
    assert len(frames) > 1000
    assert {f.label for f in frames} >= {"standby", "transition", "formation3", "grasp3", "XT"}
    assert all(f.status is None for f in frames)


def test_sim_source_is_deterministic_and_takes_a_scenario_file(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text('[[steps]]\ngesture = "standby"\nhold = 1.0\n')
    a = [f.values.tolist() for f in open_glove(f"sim://{path}?seed=4")]
    b = [f.values.tolist() for f in open_glove(f"sim://{path}?seed=4")]
    assert a == b and 81 <= len(a) <= 99  # 1 s held, ±10 % human variation


def test_sim_source_takes_the_operators_knobs():
    from handyman.sim.operator import simulate_with_truth
    from handyman.sim.scenarios import resolve_scenario

    url = "sim://XT?subject=20&seed=2&button=1&stroke_speed=40&amplitude=25"
    with open_glove(url) as src:
        frames = list(src)
    rec, _truth = simulate_with_truth(
        resolve_scenario("XT"), subject=20, seed=2, button=True, stroke_speed=40.0, amplitude=25.0
    )
    np.testing.assert_array_equal(np.array([f.values for f in frames]), rec.raw)
    assert [f.button for f in frames] == rec.button.tolist()
    assert any(f.button for f in frames) and not all(f.button for f in frames)
    assert all(f.button is None for f in open_glove("sim://XT?subject=20"))
    with open_glove("sim://everyday?minutes=0.5&subject=23") as src:
        labels = [f.label for f in src]
    assert 30.0 <= labels.count("everyday") / 90.0 <= 33.0


def test_builtin_scenarios_are_the_documented_ones():
    assert set(builtin_scenarios()) == {
        "session",
        "calibration",
        "everyday",
        "XR",
        "XT",
        "YR",
        "YT",
        "ZR",
        "ZT",
        "PG",
    }


@pytest.mark.parametrize(
    ("url", "part"),
    [
        ("/dev/ttyUSB0", "not a glove URL"),
        ("usb://x", "unknown scheme 'usb'"),
        ("serial://", "missing a device path"),
        ("replay://", "missing a file"),
        ("sim://", "missing a scenario"),
        ("serial:///dev/x?baud=fast", "baud='fast': not an integer"),
        ("serial:///dev/x?baud=-5", "baud='-5': must be > 0"),
        ("serial:///dev/x?sensors=20", "sensors='20': must be 18 or 22"),
        ("serial:///dev/x?mode=burst", "mode='burst': must be one of stream, poll"),
        ("serial:///dev/x?rate=0", "rate='0': must be > 0"),
        ("serial:///dev/x?status=yes", "status='yes': must be 0 or 1"),
        ("serial:///dev/x?parity=E", "unknown parameter 'parity'"),
        ("serial:///dev/x?rate=90&rate=100", "'rate' given twice"),
        ("serial:///dev/x?rate", "'rate' has no value"),
        ("replay://x.csv?speed=-1", "speed='-1': must be >= 0"),
        ("replay://x.csv?speed=inf", "not a finite number"),
        ("ninapro://x.mat?label=emg", "label='emg'"),
        ("sim://session?mode=4", "mode='4'"),
        ("sim://session?subject=99", "subject=99: the built-in subjects are 0..23"),
        ("sim://session?seed=1.5", "seed='1.5': not an integer"),
        ("sim://XT?stroke_speed=0", "stroke_speed='0': must be > 0"),
        ("sim://XT?amplitude=big", "amplitude='big': not a number"),
        ("sim://XT?button=yes", "button='yes': must be 0 or 1"),
        ("sim://everyday?minutes=-2", "minutes='-2': must be > 0"),
        ("sim://nosuch", "unknown scenario 'nosuch'"),
        ("sim://session#frag", "unexpected fragment"),
    ],
)
def test_bad_urls_name_the_wrong_part(url, part):
    with pytest.raises(SourceURLError) as exc:
        open_glove(url)
    assert part in str(exc.value)


def test_missing_replay_file_is_a_file_error(tmp_path):
    with pytest.raises(FileNotFoundError):
        open_glove(f"replay://{tmp_path}/none.csv")


def test_frame_is_an_immutable_message():
    f = GloveFrame(0.5, np.arange(1, 23), status=0x03, label="XT")
    assert f.button is True and f.sensors == 22
    assert f.as_dict()["ThumbRotate"] == 1
    with pytest.raises(ValueError, match="read-only"):
        f.values[0] = 9
    with pytest.raises(AttributeError):
        f.t = 1.0
    assert f == GloveFrame(0.5, np.arange(1, 23), status=0x03, label="XT")
    assert f != GloveFrame(0.5, np.arange(1, 23), status=0x01, label="XT")
    with pytest.raises(ValueError, match=r"\(22,\) or \(18,\)"):
        GloveFrame(0.0, np.arange(20))
    assert GloveFrame(0.0, np.arange(18), button=False).button is False
