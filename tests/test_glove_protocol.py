"""The sans-I/O CyberGlove protocol: frame parser, encoders, replies."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from handyman.edges.glove.protocol import (
    ERROR_GLOVE_UNPLUGGED,
    ERROR_SAMPLE,
    FrameLayout,
    FrameParser,
    GloveUnplugged,
    Sample,
    SampleError,
    decode_sample_period,
    encode_frame,
    encode_query,
    encode_sample_period,
    encode_set,
    parse_query_reply,
    parse_set_reply,
    query_reply_length,
)
from handyman.errors import GloveError

PLAIN_LAYOUTS = [
    FrameLayout(22, "stream"),
    FrameLayout(22, "poll"),
    FrameLayout(18, "stream"),
    FrameLayout(18, "poll"),
]
ALL_LAYOUTS = [
    *PLAIN_LAYOUTS,
    FrameLayout(22, "stream", status=True),
    FrameLayout(22, "poll", status=True),
    FrameLayout(22, "poll", status=True, timestamp=True),
    FrameLayout(18, "stream", status=True, timestamp=True),
]


def values_for(layout):
    return st.binary(min_size=layout.sensors, max_size=layout.sensors).map(
        lambda b: bytes(1 + (x % 254) for x in b)  # sensor bytes are 1..254
    )


def frames_of(layout, max_size=12):
    return st.lists(values_for(layout), min_size=1, max_size=max_size)


def samples(events):
    return [e.values for e in events if isinstance(e, Sample)]


def feed_chunks(parser, data, cuts):
    events = []
    points = sorted({c % (len(data) + 1) for c in cuts})
    prev = 0
    for p in [*points, len(data)]:
        events += parser.feed(data[prev:p])
        prev = p
    return events


# -- layouts and encoding -----------------------------------------------------------------


def test_frame_sizes_match_the_documented_layouts():
    assert FrameLayout(22, "poll").size == 24
    assert FrameLayout(18, "stream").size == 20
    assert FrameLayout(22, "stream", status=True).size == 27  # status + 2 unknown bytes
    assert FrameLayout(22, "poll", status=True).size == 25
    assert FrameLayout(22, "poll", status=True, timestamp=True).size == 30


def test_encode_frame_bytes():
    values = bytes(range(1, 23))
    assert encode_frame(FrameLayout(22, "poll"), values) == b"G" + values + b"\x00"
    assert encode_frame(FrameLayout(22, "stream"), values) == b"S" + values + b"\x00"
    framed = encode_frame(FrameLayout(22, "poll", status=True), values, status=0x03)
    assert framed == b"G" + values + b"\x03\x00"
    flagged = encode_frame(FrameLayout(22, "poll"), values, errors=ERROR_SAMPLE)
    assert flagged == b"G" + values + b"es\x00"
    with pytest.raises(ValueError, match="22 sensor bytes"):
        encode_frame(FrameLayout(22, "poll"), values[:-1])


@pytest.mark.parametrize("layout", ALL_LAYOUTS, ids=str)
def test_clean_stream_round_trip(layout):
    values = [bytes((i + j) % 254 + 1 for j in range(layout.sensors)) for i in range(5)]
    data = b"".join(
        encode_frame(layout, v, status=0x01 | (2 * (i % 2)), timestamp=b"\x01\x02\x03\x04\x05")
        for i, v in enumerate(values)
    )
    parser = FrameParser(layout)
    events = parser.feed(data)
    assert samples(events) == values
    assert (parser.frames, parser.resyncs, parser.bytes_discarded, parser.pending) == (5, 0, 0, 0)
    if layout.status:
        assert [e.status for e in events] == [1, 3, 1, 3, 1]
    else:
        assert all(e.status is None for e in events)
    if layout.timestamp:
        assert all(e.timestamp == b"\x01\x02\x03\x04\x05" for e in events)


def test_counters_for_garbage_between_frames():
    layout = FrameLayout(22, "stream")
    frame = encode_frame(layout, bytes([100] * 22))
    parser = FrameParser(layout)
    events = parser.feed(frame + b"\x01\x02\x03" + frame)
    assert len(samples(events)) == 2
    assert (parser.frames, parser.resyncs, parser.bytes_discarded) == (2, 1, 3)


def test_partial_frame_waits_for_the_rest():
    layout = FrameLayout(22, "stream")
    frame = encode_frame(layout, bytes([7] * 22))
    parser = FrameParser(layout)
    assert parser.feed(frame[:10]) == []
    assert parser.pending == 10
    assert samples(parser.feed(frame[10:])) == [bytes([7] * 22)]
    assert parser.pending == 0


# -- error replies ------------------------------------------------------------------------


def test_sample_error_reply_is_reported_not_delivered():
    layout = FrameLayout(22, "poll")
    values = bytes([50] * 22)
    parser = FrameParser(layout)
    events = parser.feed(encode_frame(layout, values, errors=ERROR_SAMPLE))
    assert events == [SampleError(values)]
    assert (parser.frames, parser.sample_errors, parser.bytes_discarded) == (0, 1, 0)


def test_glove_unplugged_reply():
    layout = FrameLayout(22, "poll")
    parser = FrameParser(layout)
    events = parser.feed(encode_frame(layout, bytes([50] * 22), errors=ERROR_GLOVE_UNPLUGGED))
    assert events == [GloveUnplugged()]
    assert parser.unplugged == 1


def test_short_error_replies_without_sensor_bytes():
    parser = FrameParser(FrameLayout(22, "poll"))
    assert parser.feed(b"Geg\x00Ges\x00") == [GloveUnplugged(), SampleError(b"")]
    assert parser.bytes_discarded == 0


def test_both_error_codes_unplugged_wins():
    layout = FrameLayout(22, "poll")
    parser = FrameParser(layout)
    events = parser.feed(encode_frame(layout, bytes([50] * 22), errors=b"eseg"))
    assert events == [GloveUnplugged()]


def test_unknown_error_code_is_a_broken_frame():
    layout = FrameLayout(22, "poll")
    good = encode_frame(layout, bytes([9] * 22))
    parser = FrameParser(layout)
    events = parser.feed(encode_frame(layout, bytes([50] * 22), errors=b"ex") + good)
    assert samples(events) == [bytes([9] * 22)]
    assert parser.resyncs == 1 and parser.bytes_discarded == 26


def test_zero_inside_a_frame_loses_that_frame_only():
    layout = FrameLayout(22, "stream")
    a, b, c = (bytes([v] * 22) for v in (10, ord("S"), 30))  # b's bytes look like lead bytes
    broken = bytearray(encode_frame(layout, b))
    broken[5] = 0
    parser = FrameParser(layout)
    events = parser.feed(encode_frame(layout, a) + bytes(broken) + encode_frame(layout, c))
    assert samples(events) == [a, c]
    assert parser.resyncs == 1


# -- properties ----------------------------------------------------------------------------


@settings(max_examples=300, deadline=None)
@given(
    layout=st.sampled_from(ALL_LAYOUTS),
    data=st.binary(max_size=400),
    cuts=st.lists(st.integers(0, 400), max_size=8),
)
def test_any_bytes_never_raise_and_chunking_does_not_matter(layout, data, cuts):
    whole = FrameParser(layout)
    events = whole.feed(data)
    chunked = FrameParser(layout)
    assert feed_chunks(chunked, data, cuts) == events
    for attr in ("frames", "resyncs", "bytes_discarded", "sample_errors", "unplugged", "pending"):
        assert getattr(chunked, attr) == getattr(whole, attr), attr
    assert whole.frames == len(samples(events))
    assert all(isinstance(e, Sample | SampleError | GloveUnplugged) for e in events)
    assert whole.pending + whole.bytes_discarded <= len(data)


@st.composite
def garbled_stream(draw):
    # Status and timestamp bytes are non-zero here, as a glove sends them (status bit 0 =
    # glove plugged in); docs/glove.md says what a zero there would risk.
    layout = draw(st.sampled_from(ALL_LAYOUTS))
    frames = draw(frames_of(layout))
    garbage = draw(
        st.lists(st.binary(max_size=30), min_size=len(frames) + 1, max_size=len(frames) + 1)
    )
    data = b"".join(g + encode_frame(layout, v) for g, v in zip(garbage, frames, strict=False))
    return layout, frames, data + garbage[-1]


def is_subsequence(needles, haystack):
    it = iter(haystack)
    return all(any(n == h for h in it) for n in needles)


@settings(max_examples=300, deadline=None)
@given(garbled_stream())
def test_garbage_between_frames_costs_no_frame(case):
    layout, frames, data = case
    got = samples(FrameParser(layout).feed(data))
    assert is_subsequence(frames, got)


@st.composite
def corrupted_stream(draw, *, isolated):
    """Frames of which some are broken (a byte lost, a 0x00 in the data, a bad terminator).

    ``isolated``: never two broken frames in a row.
    """
    layout = draw(st.sampled_from(PLAIN_LAYOUTS))
    frames = draw(frames_of(layout))
    chunks, intact = [], []
    previous_broken = False
    for v in frames:
        b = bytearray(encode_frame(layout, v))
        kinds = ["none"] if isolated and previous_broken else ["none", "drop", "zero", "terminator"]
        kind = draw(st.sampled_from(kinds))
        if kind == "drop":
            del b[draw(st.integers(0, len(b) - 1))]
        elif kind == "zero":
            b[draw(st.integers(1, layout.sensors))] = 0
        elif kind == "terminator":
            b[-1] = draw(st.integers(1, 255))
        else:
            intact.append(v)
        previous_broken = kind != "none"
        chunks.append(bytes(b))
    return layout, intact, b"".join(chunks)


@settings(max_examples=300, deadline=None)
@given(corrupted_stream(isolated=True))
def test_a_broken_frame_costs_only_itself(case):
    layout, intact, data = case
    assert samples(FrameParser(layout).feed(data)) == intact


@settings(max_examples=300, deadline=None)
@given(corrupted_stream(isolated=False))
def test_runs_of_broken_frames_cost_no_intact_frame(case):
    # Without a checksum, two adjacent broken frames can line up into one false frame
    # (a data byte equal to the lead byte, a 0x00 where a terminator would be); intact
    # frames are still all delivered, in order.
    layout, intact, data = case
    assert is_subsequence(intact, samples(FrameParser(layout).feed(data)))


# -- commands and replies --------------------------------------------------------------------


@pytest.mark.parametrize(
    ("rate", "words"),
    [
        (100.0, (1152, 1)),
        (45.0, (2560, 1)),
        (10.0, (11520, 1)),
        (1.0, (57600, 2)),
        (90.0, (1280, 1)),
    ],
)
def test_sample_period_words_match_the_known_t_values(rate, words):
    cmd = encode_sample_period(rate)
    assert cmd[:1] == b"T"
    assert (int.from_bytes(cmd[1:3], "big"), int.from_bytes(cmd[3:5], "big")) == words
    assert decode_sample_period(cmd[1:]) == pytest.approx(1.0 / rate, rel=1e-12)


@settings(max_examples=200, deadline=None)
@given(st.floats(min_value=0.05, max_value=10000.0))
def test_sample_period_round_trip_within_one_tick(rate):
    period = decode_sample_period(encode_sample_period(rate)[1:])
    ticks = 115200 / rate
    # Half a tick from rounding to whole ticks, then half of w2 ticks from rounding w1
    # when the ticks had to be split into w1 * w2 (w2 the smallest multiplier that fits).
    w2 = -(-max(1, round(ticks)) // 0xFFFF)
    assert abs(period * 115200 - ticks) <= 0.5 + 0.5 * w2 + 1e-9


def test_set_and_query_encoding_and_replies():
    assert encode_set(b"N", 22) == b"N\x16"
    assert encode_query(b"S") == b"?S"
    assert query_reply_length(b"T") == 7
    parse_set_reply(b"N\x00", b"N")
    assert parse_query_reply(b"?S\x16\x00", b"S") == b"\x16"
    with pytest.raises(GloveError, match="expected"):
        parse_set_reply(b"Ne", b"N")
    with pytest.raises(GloveError, match=r"\?S"):
        parse_query_reply(b"?N\x16\x00", b"S")
    with pytest.raises(ValueError, match="unknown query"):
        encode_query(b"Z")
