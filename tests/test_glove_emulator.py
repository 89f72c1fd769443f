"""The emulated CyberGlove's command handling and fault injection (no I/O)."""

import numpy as np
import pytest

from handyman.core.frame import GloveFrame
from handyman.edges.glove.emulator import EmulatorCore, Faults
from handyman.edges.glove.protocol import FrameLayout, FrameParser, Sample, SampleError
from handyman.errors import GloveError

N_FRAMES = 50


def frames(n=N_FRAMES, sensors=22, seed=0):
    rng = np.random.default_rng(seed)
    return [GloveFrame(i / 90, rng.integers(1, 255, sensors)) for i in range(n)]


def test_queries_answer_settings():
    core = EmulatorCore(frames(), sensors=22, rate=100.0)
    assert core.receive(b"?S") == b"?S\x16\x00"
    assert core.receive(b"?N?U?D?F") == b"?N\x16\x00?U\x00\x00?D\x00\x00?F\x00\x00"
    assert core.receive(b"?G") == b"?G\x03\x00"  # initialised, glove plugged in
    assert core.receive(b"?T") == b"?T\x04\x80\x00\x01\x00"  # 1152 x 1 ticks = 100 Hz


def test_set_commands_echo_and_take_effect():
    core = EmulatorCore(frames(), sensors=22)
    assert core.receive(b"N\x12U\x01D\x01F\x01") == b"N\x00U\x00D\x00F\x00"
    assert (core.sensors, core.status_on, core.timestamp_on, core.filter_on) == (
        18,
        True,
        True,
        True,
    )
    assert core.receive(b"T\x05\x00\x00\x01") == b"T\x00"
    assert core.period == pytest.approx(1 / 90)
    assert core.receive(b"?T") == b"?T\x05\x00\x00\x01\x00"
    assert core.receive(b"L\x01W\x00K\x01\x02\x03") == b"L\x00W\x00K\x00"  # acknowledged only


def test_poll_reply_is_the_next_frame_in_the_current_layout():
    src = frames()
    core = EmulatorCore(src, sensors=22)
    reply = core.receive(b"G")
    assert reply == b"G" + src[0].values.tobytes() + b"\x00"
    core.receive(b"N\x12U\x01")
    reply = core.receive(b"G")
    layout = FrameLayout(18, "poll", status=True)
    (event,) = FrameParser(layout).feed(reply)
    assert event == Sample(src[1].values[:18].tobytes(), status=0x01)


def test_stream_start_and_both_stop_forms():
    core = EmulatorCore(frames())
    assert core.receive(b"S") == b"" and core.streaming
    core.receive(b"^c")
    assert not core.streaming
    core.receive(b"S")
    core.receive(b"\x03")
    assert not core.streaming


def test_reset_commands_reply_and_restore_defaults():
    core = EmulatorCore(frames(), sensors=22)
    core.receive(b"N\x12U\x01S")
    assert core.receive(b"^I") == b"^I\r\n\x00"
    assert (core.sensors, core.status_on, core.streaming) == (22, False, False)
    assert core.receive(b"^R") == b"^R\r\n\x00"


def test_partial_commands_wait_and_unknown_bytes_are_ignored():
    core = EmulatorCore(frames())
    assert core.receive(b"?") == b""
    assert core.receive(b"S") == b"?S\x16\x00"
    assert core.receive(b"zZ\xff") == b""
    assert core.ignored == 3
    assert core.receive(b"N") == b""
    assert core.receive(b"\x30") == b""  # 48 sensors: more than fitted, refused silently
    assert core.sensors == 22


def test_values_are_clipped_to_what_a_glove_sends():
    values = np.full(22, 100, dtype=np.uint8)
    values[0], values[1] = 0, 255
    core = EmulatorCore([GloveFrame(0.0, values)])
    reply = core.receive(b"G")
    assert reply[1] == 1 and reply[2] == 254


def test_source_end_and_button_in_status():
    src = [GloveFrame(0.0, np.full(22, 9), button=True)]
    core = EmulatorCore(src)
    core.receive(b"U\x01")
    assert core.receive(b"G")[-2] == 0x03  # plugged + button
    assert core.receive(b"G") == b""
    assert core.state == "ended"


@pytest.mark.parametrize("kind", ["garbage", "drop", "zero", "sample_error"])
def test_each_fault_is_logged_and_breaks_exactly_the_logged_frames(kind):
    src = frames(200)
    core = EmulatorCore(src, faults=Faults(**{kind: 0.2, "seed": 4}))
    parser = FrameParser(FrameLayout(22, "poll"))
    events = []
    for _ in src:
        events += parser.feed(core.receive(b"G"))
    hit = {k for k, f in core.log if f == kind}
    assert 10 < len(hit) < 80  # 20 % of 200, loosely
    got = [e.values for e in events if isinstance(e, Sample)]
    broken = set() if kind == "garbage" else hit
    assert got == [f.values.tobytes() for i, f in enumerate(src) if i not in broken]
    if kind == "sample_error":
        assert sum(isinstance(e, SampleError) for e in events) == len(hit) == parser.sample_errors


def test_unplug_mute_and_hangup_faults():
    core = EmulatorCore(frames(), faults=Faults(unplug_after=2))
    core.receive(b"G")
    core.receive(b"G")
    assert core.receive(b"?G") == b"?G\x01\x00"
    assert core.receive(b"G").endswith(b"eg\x00")
    muted = EmulatorCore(frames(), faults=Faults(mute_after=1))
    assert muted.receive(b"G")
    assert muted.receive(b"G") == b"" and muted.state == "mute"
    assert muted.receive(b"?S") == b""
    hung = EmulatorCore(frames(), faults=Faults(hangup_after=0))
    assert hung.receive(b"G") == b"" and hung.state == "hangup"


def test_unplugged_either_way_sends_the_same_e_g_reply():
    """Pulled out from outside or by ``unplug_after``: the same reply, log entry and count
    (from outside the source moves on; the fault takes no more frames from it)."""
    replies = {}
    for how in ("outside", "fault"):
        src = iter(frames())
        core = EmulatorCore(src, faults=Faults(unplug_after=2) if how == "fault" else None)
        core.receive(b"GG")
        core.unplugged = how == "outside"
        assert core.receive(b"?G") == b"?G\x01\x00"
        replies[how] = core.receive(b"G")
        assert (core.sent, core.log) == (3, [(2, "unplug")])
        assert len(list(src)) == N_FRAMES - (3 if how == "outside" else 2)
    assert replies["outside"] == replies["fault"]
    assert replies["fault"] == b"G" + frames()[1].values.astype(np.uint8).tobytes() + b"eg\x00"


def test_rail_sensor_is_checked():
    for bad in (22, 30, -1):
        with pytest.raises(
            ValueError, match=rf"rail_sensor is a wire position in 0\.\.21, got {bad}"
        ):
            Faults.parse(f"rail-after=0,rail-sensor={bad}")
    core = EmulatorCore(frames(), faults=Faults.parse("rail-after=0,rail-sensor=21,rail-value=1"))
    event = FrameParser(FrameLayout(22, "poll")).feed(core.receive(b"G"))[0]
    assert event.values == bytes(frames()[0].values[:21].astype(np.uint8)) + b"\x01"
    with pytest.raises(GloveError, match="rail-sensor=20 is past this glove's 18 sensors"):
        EmulatorCore(frames(sensors=18), sensors=18, faults=Faults(rail_sensor=20))


def test_fault_spec_parsing():
    f = Faults.parse("garbage=0.05, drop=0.01,sample-error=0.5,unplug-after=7,seed=3")
    assert f == Faults(garbage=0.05, drop=0.01, sample_error=0.5, unplug_after=7, seed=3)
    assert Faults.parse("") == Faults()
    with pytest.raises(ValueError, match="bad fault 'noise=1'"):
        Faults.parse("noise=1")
    with pytest.raises(ValueError, match="bad value"):
        Faults.parse("drop=lots")
    with pytest.raises(ValueError, match="probability"):
        Faults.parse("drop=2")
    with pytest.raises(ValueError, match="frame count"):
        Faults(hangup_after=-1)
