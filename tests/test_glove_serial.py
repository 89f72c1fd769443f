"""The real serial driver (pyserial) against the byte-level emulator on a pty."""

import os
import pty
import time

import numpy as np
import pytest

pytest.importorskip("serial", reason="the serial driver needs pyserial (extra 'serial')")

from _helpers import wait_until
from handyman.core.frame import GloveFrame
from handyman.edges.glove import open_glove
from handyman.edges.glove.emulator import Faults, GloveEmulator
from handyman.edges.glove.serial import SerialGlove
from handyman.errors import GloveDisconnected, GloveError

N_FRAMES = 120
FAST = 1000.0  # Hz: the emulator streams a frame per ms, so a test takes ~0.1 s
TIMEOUT = 0.5  # s, the driver's read timeout in these tests
SLACK = 2.0  # s allowed on top of TIMEOUT before an error counts as a hang


def source_frames(n=N_FRAMES, sensors=22, seed=0, button=None):
    rng = np.random.default_rng(seed)
    return [
        GloveFrame(
            i / 90, rng.integers(1, 255, sensors), button=None if button is None else i % 2 == 1
        )
        for i in range(n)
    ]


def read_all(glove):
    """Frames until the glove disconnects; returns (frames, the error)."""
    got = []
    try:
        for frame in glove:
            got.append(frame)
    except GloveDisconnected as exc:
        return got, exc
    raise AssertionError("a finite emulated source must end in GloveDisconnected")


def expected_values(src, emulator, broken_kinds):
    broken = {k for k, kind in emulator.core.log if kind in broken_kinds}
    return [f.values.tolist() for i, f in enumerate(src[: emulator.core.sent]) if i not in broken]


@pytest.mark.parametrize("mode", ["stream", "poll"])
def test_clean_link_delivers_every_frame_in_order(mode):
    src = source_frames()
    with GloveEmulator(src) as emu:
        glove = open_glove(f"serial://{emu.port}?mode={mode}&rate={FAST:g}&timeout={TIMEOUT}")
        with glove:
            assert (glove.sensors, glove.fitted) == (22, 22)
            assert glove.rate == pytest.approx(FAST, rel=0.01)
            got, err = read_all(glove)
            assert "closed" in str(err)
            assert [f.values.tolist() for f in got] == [f.values.tolist() for f in src]
            assert (
                str(glove.stats)
                == f"{N_FRAMES} frames, 0 resyncs, 0 bytes discarded, 0 sample errors"
            )
            times = [f.t for f in got]
            assert times == sorted(times)


@pytest.mark.parametrize("mode", ["stream", "poll"])
@pytest.mark.parametrize("kind", ["garbage", "drop", "zero", "sample_error"])
def test_each_fault_costs_at_most_the_broken_frame(mode, kind):
    src = source_frames()
    faults = Faults(**{kind: 0.1, "seed": 11})
    with GloveEmulator(src, faults=faults) as emu:
        with SerialGlove("test", emu.port, mode=mode, rate=FAST, timeout=TIMEOUT) as glove:
            got, _ = read_all(glove)
            stats = glove.stats
        hits = sum(1 for _, k in emu.core.log if k == kind)
        assert hits > 3
        broken = () if kind == "garbage" else (kind,)
        assert [f.values.tolist() for f in got] == expected_values(src, emu, broken)
        if kind == "sample_error":
            assert stats.sample_errors == hits
        else:
            assert stats.resyncs > 0 and stats.bytes_discarded > 0


@pytest.mark.parametrize("mode", ["stream", "poll"])
def test_glove_unplugged_from_interface_unit(mode):
    with (
        GloveEmulator(source_frames(), faults=Faults(unplug_after=30)) as emu,
        SerialGlove("test", emu.port, mode=mode, rate=FAST, timeout=TIMEOUT) as glove,
    ):
        got, err = read_all(glove)
    assert len(got) == 30
    assert "unplugged" in str(err) and "'e g'" in str(err)


@pytest.mark.parametrize("mode", ["stream", "poll"])
def test_silent_glove_times_out_instead_of_hanging(mode):
    with (
        GloveEmulator(source_frames(), faults=Faults(mute_after=20)) as emu,
        SerialGlove("test", emu.port, mode=mode, rate=FAST, timeout=TIMEOUT) as glove,
    ):
        start = time.monotonic()
        got, err = read_all(glove)
        waited = time.monotonic() - start
    assert len(got) == 20
    assert f"within {TIMEOUT:g} s" in str(err)
    assert waited < TIMEOUT + SLACK


@pytest.mark.parametrize("mode", ["stream", "poll"])
def test_pulled_cable_is_a_disconnect(mode):
    with (
        GloveEmulator(source_frames(), faults=Faults(hangup_after=25)) as emu,
        SerialGlove("test", emu.port, mode=mode, rate=FAST, timeout=TIMEOUT) as glove,
    ):
        start = time.monotonic()
        got, err = read_all(glove)
        waited = time.monotonic() - start
    assert len(got) == 25
    assert emu.port in str(err)
    assert waited < TIMEOUT + SLACK


def test_status_byte_carries_the_wrist_button():
    src = source_frames(20, button=True)
    with (
        GloveEmulator(src) as emu,
        SerialGlove("test", emu.port, rate=FAST, status=True, timeout=TIMEOUT) as glove,
    ):
        assert glove.layout.size == 27
        got, _ = read_all(glove)
    assert [f.button for f in got] == [f.button for f in src]
    assert all(f.status & 0x01 for f in got)  # glove plugged in


def test_timestamp_layout_in_poll_mode():
    src = source_frames(10)
    with (
        GloveEmulator(src) as emu,
        SerialGlove(
            "test", emu.port, mode="poll", rate=FAST, status=True, timestamp=True, timeout=TIMEOUT
        ) as glove,
    ):
        assert glove.layout.size == 30
        got, _ = read_all(glove)
    assert [f.values.tolist() for f in got] == [f.values.tolist() for f in src]


def test_eighteen_sensor_glove():
    src = source_frames(15, sensors=18)
    url = "serial://{}?sensors=18&rate={:g}&timeout={}"
    with (
        GloveEmulator(src, sensors=18) as emu,
        open_glove(url.format(emu.port, FAST, TIMEOUT)) as glove,
    ):
        assert glove.sensors == 18
        got, _ = read_all(glove)
    assert [f.values.tolist() for f in got] == [f.values.tolist() for f in src]


def test_sensor_count_mismatch_is_an_error():
    with (
        GloveEmulator(source_frames(5)) as emu,
        pytest.raises(GloveError, match=r"sensors=18, the glove .* has 22"),
    ):
        open_glove(f"serial://{emu.port}?sensors=18&timeout={TIMEOUT}")


def test_emulator_paces_at_the_commanded_rate():
    with (
        GloveEmulator(source_frames(10), rate=1000.0) as emu,
        SerialGlove("test", emu.port, rate=90.0, timeout=TIMEOUT) as glove,
    ):
        assert emu.core.period == pytest.approx(1 / 90)
        assert glove.rate == pytest.approx(90.0)


def test_close_stops_the_stream():
    with GloveEmulator(source_frames(1000)) as emu:
        glove = SerialGlove("test", emu.port, rate=FAST, timeout=TIMEOUT)
        next(glove)
        assert emu.core.streaming
        glove.close()
        assert wait_until(lambda: not emu.core.streaming, SLACK, interval=0.01)
        glove.close()  # twice is harmless
        with pytest.raises(StopIteration):
            next(glove)


def test_nothing_answering_is_a_clear_disconnect():
    master, slave = pty.openpty()
    try:
        start = time.monotonic()
        with pytest.raises(GloveDisconnected, match=r"no answer to '\?S'"):
            SerialGlove("test", os.ttyname(slave), timeout=TIMEOUT)
        assert time.monotonic() - start < TIMEOUT + SLACK
    finally:
        os.close(master)
        os.close(slave)


def test_missing_port_is_a_clear_disconnect(tmp_path):
    with pytest.raises(GloveDisconnected, match="cannot open"):
        open_glove(f"serial://{tmp_path}/ttyNONE")


def test_a_failing_source_stops_the_emulator_and_is_reported():
    def failing():
        yield from source_frames(3)
        raise GloveError("source broke")

    with (
        GloveEmulator(failing()) as emu,
        SerialGlove("test", emu.port, rate=FAST, timeout=TIMEOUT) as glove,
    ):
        got, _ = read_all(glove)
    assert len(got) == 3
    assert isinstance(emu.error, GloveError) and emu.wait(0)
