"""``handyman record``, ``handyman glove info`` and ``handyman glove emulate``."""

import os
import signal
import subprocess
import sys

import numpy as np
import pytest

from _helpers import wait_until
from handyman.cli import main
from handyman.edges.glove import Recording, read_recording, write_recording

PROC_TIMEOUT = 30.0  # s: longest any subprocess here may live


def test_record_a_simulated_session(tmp_path, capsys):
    out = tmp_path / "xt.csv"
    assert (
        main(
            ["record", "--glove", "sim://XT?seed=1&subject=2", "--seconds", "2", "--out", str(out)]
        )
        == 0
    )
    err = capsys.readouterr().err
    rec = read_recording(out)
    assert len(rec) == 180 and rec.sensors == 22  # 2 s at 90 Hz
    assert rec.labels is not None and rec.labels[0] == "standby"
    assert rec.meta["source"] == "sim://XT?seed=1&subject=2" and rec.meta["rate"] == "90"
    # not a terminal: one progress line per second of glove time, then a summary
    assert err.count("recording ") == 2
    assert f"wrote {out}: 180 frames, done" in err


def test_record_stops_at_the_end_of_a_short_source(tmp_path, capsys):
    src = tmp_path / "src.csv"
    write_recording(src, Recording(np.arange(10) / 90, np.full((10, 22), 5, dtype=np.uint8)))
    out = tmp_path / "out.csv"
    assert (
        main(["record", "--glove", f"replay://{src}?speed=0", "--seconds", "5", "--out", str(out)])
        == 0
    )
    assert "10 frames, source ended after 0.10 s" in capsys.readouterr().err
    assert len(read_recording(out)) == 10


def test_record_errors_are_one_line(tmp_path, capsys):
    assert (
        main(
            [
                "record",
                "--glove",
                "sim://session?mode=7",
                "--seconds",
                "1",
                "--out",
                str(tmp_path / "x.csv"),
            ]
        )
        == 2  # a mistake in the --glove URL is an argument mistake (it was 1)
    )
    err = capsys.readouterr().err.strip()
    assert (
        err.startswith("handyman: error: sim://session?mode=7: parameter mode='7'")
        and "\n" not in err
    )
    with pytest.raises(SystemExit) as exc:
        main(["record", "--glove", "sim://XT", "--seconds", "0", "--out", "x.csv"])
    assert exc.value.code == 2


def test_glove_info_on_a_simulated_source(capsys):
    assert main(["glove", "info", "sim://session?seed=3", "--frames", "25"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "sim://session?seed=3: 22 sensors, 90 Hz"
    assert out[1].startswith("values in order: ThumbRotate ThumbMCP")
    lines = [ln for ln in out if ln.strip().endswith("standby")]
    assert len(lines) == 4  # frames 1, 10, 19 (every 0.1 s of glove time) and 25
    assert len(lines[0].split()) == 2 + 22 + 1  # time, "s", 22 values, label
    assert out[-1] == "25 frames, 0 resyncs, 0 bytes discarded, 0 sample errors"


def test_glove_info_bad_url(capsys):
    assert main(["glove", "info", "nope://x"]) == 2  # an argument mistake (it was 1)
    assert "unknown scheme 'nope'" in capsys.readouterr().err


def test_glove_info_and_record_on_the_emulator(tmp_path, capsys):
    pytest.importorskip("serial", reason="needs pyserial")
    from handyman.core.frame import GloveFrame
    from handyman.edges.glove.emulator import Faults, GloveEmulator

    frames = [GloveFrame(i / 90, np.full(22, 1 + i % 200), button=i % 2 == 0) for i in range(400)]
    with GloveEmulator(frames, faults=Faults(hangup_after=300)) as emu:
        url = f"serial://{emu.port}?rate=1000&status=1&timeout=0.5"
        assert main(["glove", "info", url, "--frames", "3"]) == 0
        out = capsys.readouterr().out
        assert (
            "22 sensors" in out and "stream mode, status byte on" in out and "27-byte frames" in out
        )
        assert "button 1" in out
        path = tmp_path / "live.csv"
        assert main(["record", "--glove", url, "--seconds", "60", "--out", str(path)]) == 1
        err = capsys.readouterr().err
    assert "handyman: kept" in err and "handyman: error:" in err
    rec = read_recording(path)
    assert 250 < len(rec) < 300 and rec.button is not None  # info used the first frames


def _interruptible() -> None:
    """In the child before exec: Ctrl-C as in a terminal. A signal ignored or blocked in
    the parent (which a library or an earlier test may leave so) is inherited across exec,
    and Python installs its KeyboardInterrupt only for a SIGINT that is not ignored."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_SETMASK, [])


def run_emulate(args):
    """Start ``handyman glove emulate``; returns (port, process)."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "handyman", "glove", "emulate", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_interruptible,
    )
    port = proc.stdout.readline().strip()
    return port, proc


def test_emulate_serves_until_interrupted():
    pytest.importorskip("serial", reason="needs pyserial")
    from handyman.edges.glove.serial import SerialGlove

    port, proc = run_emulate(["--from", "sim://session?seed=2", "--faults", "garbage=0.1,seed=1"])
    try:
        assert port.startswith("/dev/")
        with SerialGlove("cli", port, rate=1000.0, timeout=2.0) as glove:
            got = [next(glove) for _ in range(50)]
        assert all(f.sensors == 22 for f in got)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=PROC_TIMEOUT)
    finally:
        if proc.poll() is None:  # reap it and close its pipes: nothing leaks into later tests
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0
    assert "emulating a 22-sensor CyberGlove on " + port in err
    assert "interrupted: sent" in err and "garbage" in err


def test_emulate_ends_with_its_source(tmp_path):
    pytest.importorskip("serial", reason="needs pyserial")
    from handyman.edges.glove.serial import SerialGlove
    from handyman.errors import GloveDisconnected

    src = tmp_path / "src.csv"
    write_recording(src, Recording(np.arange(30) / 90, np.full((30, 22), 7, dtype=np.uint8)))
    link = tmp_path / "glove"
    port, proc = run_emulate(["--from", f"replay://{src}", "--link", str(link)])
    try:
        assert wait_until(link.exists, PROC_TIMEOUT, interval=0.01)
        assert os.path.realpath(link) == port
        with SerialGlove("cli", str(link), rate=1000.0, timeout=2.0) as glove:
            got = []
            with pytest.raises(GloveDisconnected):
                for frame in glove:
                    got.append(frame)
        _, err = proc.communicate(timeout=PROC_TIMEOUT)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert len(got) == 30
    assert proc.returncode == 0 and "source ended: sent 30 frames" in err
    assert not link.exists()


def test_emulate_rejects_a_bad_fault_spec(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["glove", "emulate", "--from", "sim://XT", "--faults", "smoke=1"])
    assert exc.value.code == 2
    assert "bad fault 'smoke=1'" in capsys.readouterr().err
