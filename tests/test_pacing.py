"""Live pacing: stored glove sources play at ``--speed`` times their real rate in the commands
a person watches (``coach``, ``calibrate``, ``master``), on an injected clock (no sleeps)."""

from __future__ import annotations

import numpy as np
import pytest

import handyman.edges.glove as glove
import handyman.edges.loops.runner as runner
from handyman.cli import main
from handyman.core.frame import GloveFrame
from handyman.edges.glove import open_glove
from handyman.edges.glove.recording import Recording, write_recording

RATE = 90.0


class FakeClock:
    """Time advances only by sleeping; every sleep is kept."""

    def __init__(self) -> None:
        self.t = 0.0
        self.sleeps: list[float] = []

    def now(self) -> float:
        return self.t

    def sleep(self, seconds: float) -> None:
        self.sleeps.append(seconds)
        self.t += max(seconds, 0.0)


def released(src, n: int, clock: FakeClock) -> tuple[np.ndarray, np.ndarray]:
    """(clock time at which each of the first ``n`` frames came, their glove times)."""
    at, t = [], []
    for frame in src:
        at.append(clock.now())
        t.append(frame.t)
        if len(at) == n:
            break
    return np.array(at), np.array(t)


@pytest.mark.parametrize("speed", [1.0, 2.0, 0.5])
def test_a_stored_source_releases_frames_at_speed_times_its_rate(speed):
    clock = FakeClock()
    with open_glove("sim://XT", clock=clock, speed=speed) as src:
        at, t = released(src, 20, clock)
    assert src.rate == RATE
    np.testing.assert_allclose(np.diff(t), 1 / RATE, rtol=1e-9)
    np.testing.assert_allclose(at, (t - t[0]) / speed, atol=1e-9)  # frame k at k/(rate*speed)


def test_speed_zero_never_waits():
    clock = FakeClock()
    with open_glove("sim://XT?speed=1", clock=clock, speed=0.0) as src:
        at, _ = released(src, 50, clock)
    assert clock.sleeps == [] and (at == 0).all()


def test_the_schemes_defaults_stay_for_batch_commands(tmp_path):
    """Without ``speed`` a sim:// source runs as fast as it is read, a replay:// one in real
    time, as before; the argument replaces the URL's value."""
    clock = FakeClock()
    with open_glove("sim://XT", clock=clock) as src:
        released(src, 10, clock)
    assert clock.sleeps == []
    frames = [GloveFrame(k / RATE, np.zeros(22)) for k in range(10)]
    path = tmp_path / "r.csv"
    write_recording(path, Recording.from_frames(frames, rate=RATE))
    for url, speed, expect in [
        (f"replay://{path}", None, 9 / RATE),
        (f"replay://{path}?speed=3", None, 3 / RATE),
        (f"replay://{path}?speed=3", 1.0, 9 / RATE),
    ]:
        clock = FakeClock()
        with open_glove(url, clock=clock, speed=speed) as src:
            at, _ = released(src, 10, clock)
        assert at[-1] == pytest.approx(expect)


class Opened:
    """``open_glove`` on a fake clock, remembering the ``speed`` each command asked for."""

    def __init__(self, monkeypatch) -> None:
        self.clock = FakeClock()
        self.speeds: list[float | None] = []
        real = glove.open_glove

        def fake(url, *, clock=None, paced=True, speed=None):
            self.speeds.append(speed)
            return real(url, clock=self.clock, paced=paced, speed=speed)

        monkeypatch.setattr(glove, "open_glove", fake)


@pytest.mark.parametrize(
    ("extra", "speed", "played"),
    [([], 1.0, 1.0), (["--speed", "2"], 2.0, 0.5), (["--speed", "0"], 0.0, 0.0)],
)
def test_coach_plays_sim_in_real_time_unless_told(monkeypatch, capsys, extra, speed, played):
    opened = Opened(monkeypatch)
    url = "sim://XT"
    assert main(["coach", "--glove", url, "--gesture", "XT", "--duration", "1", *extra]) == 0
    assert "summary:" in capsys.readouterr().out
    assert opened.speeds == [speed]
    # 1 s of glove time (frames 0..90) took 1/speed s on the clock
    assert opened.clock.t == pytest.approx(played, abs=1e-9)


def test_coach_takes_the_urls_speed_and_refuses_a_contradiction(monkeypatch, capsys):
    opened = Opened(monkeypatch)
    args = ["coach", "--glove", "sim://XT?speed=4", "--gesture", "XT", "--duration", "1"]
    assert main(args) == 0
    assert opened.speeds == [4.0] and opened.clock.t == pytest.approx(0.25)
    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:
        main([*args, "--speed", "2"])
    assert exc.value.code == 2
    assert "--speed 2 and the URL's speed=4 disagree" in capsys.readouterr().err


def test_coach_on_sim_xt_at_speed_zero_runs_as_before(capsys):
    args = ["coach", "--glove", "sim://XT", "--gesture", "XT", "--duration", "12", "--speed", "0"]
    assert main(args) == 0
    out = capsys.readouterr().out
    summary = out[out.index("summary:\n") :].splitlines()
    assert summary[2].split()[:2] == ["XT", "1/1"]  # the operator performs XT
    assert summary[-1] == "achieved 1 of 1 tasks"


def test_calibrate_paces_its_session(monkeypatch, capsys, tmp_path):
    opened = Opened(monkeypatch)
    out = tmp_path / "u.toml"
    args = ["calibrate", "--glove", "sim://calibration?subject=1", "--out", str(out), "--yes"]
    args += ["--mode", "5", "--seconds", "1", "--speed", "4"]
    assert main(args) == 0
    capsys.readouterr()
    assert opened.speeds == [4.0]
    from handyman.edges.glove.recording import read_recording

    kept = read_recording(tmp_path / "u.recording.csv")
    # every frame read was paced: the clock ran a quarter of the glove time kept (within
    # the one frame the session reads past the last it keeps)
    span = kept.t[-1] - kept.t[0]
    assert -1e-6 <= opened.clock.t - span / 4 <= 1 / (4 * RATE) + 1e-6  # t kept to 1 µs
    with pytest.raises(SystemExit):
        main(["calibrate", "--from-recording", str(tmp_path / "x.csv"), "--out", "v.toml",
              "--speed", "1"])  # fmt: skip
    assert "--speed is for a session with --glove" in capsys.readouterr().err


def test_master_paces_a_stored_source_and_never_a_live_glove(monkeypatch, capsys):
    clock = FakeClock()
    calls: list[dict] = []
    real = runner.run_master

    def paced(frames, loop, **kw):
        calls.append(kw)
        return real(frames, loop, clock=clock, **kw)

    monkeypatch.setattr(runner, "run_master", paced)
    url = "sim://XT?minutes=0.05"  # 3 s of glove time
    assert main(["master", "--glove", url, "--slave", "udp://127.0.0.1:9", "--tail", "0"]) == 0
    capsys.readouterr()
    assert calls[0]["speed"] == 1.0 and calls[0]["pace_frames"] is True
    with glove.open_glove(url, paced=False) as src:
        t = np.array([f.t for f in src])
    assert clock.t == pytest.approx(t[-1] - t[0], abs=1e-9)


def test_run_master_leaves_a_self_paced_source_alone_but_paces_the_tail():
    from handyman.core.master.pipeline import MasterPipeline
    from handyman.core.recognizers import make_recognizer
    from handyman.edges.library import load_library

    class Discard:
        def send(self, data: bytes) -> None:
            pass

    lib = load_library(None)
    pipeline = MasterPipeline.for_library(lib, make_recognizer("fuzzy", lib), rate=RATE, sensors=22)
    frames = [GloveFrame(k / RATE, np.zeros(22)) for k in range(30)]
    clock = FakeClock()
    loop = runner.MasterLoop.around(pipeline, Discard())
    runner.run_master(frames, loop, clock=clock, speed=1.0, pace_frames=False, rate=RATE, tail=5)
    assert clock.sleeps == pytest.approx([1 / RATE] * 5)  # the tail's 5 frames only
