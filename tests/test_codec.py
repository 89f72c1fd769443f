"""The one-byte link codec: round trips, all 256 bytes, quantization, and the documented table."""

import math
import re
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from handyman.core.link.codec import (
    LEVELS,
    STATE_TAG,
    STATE_WORDS,
    STEP,
    InvalidWord,
    StateWord,
    ValueWord,
    decode,
    dequantize,
    encode,
    quantize,
)
from handyman.core.master.machine import MasterState, MasterStatus
from handyman.core.vocabulary import MODE_DOFS, Dof
from handyman.errors import CodecError

PROTOCOL_MD = Path(__file__).parent.parent / "docs" / "protocol.md"

N_STATE_WORDS = 25
N_VALUE_WORDS = 6 * 31 + 16
N_INVALID = 256 - N_STATE_WORDS - N_VALUE_WORDS


def every_master_status():
    out = []
    for state in MasterState:
        if state.kind == "manipulation":
            out += [MasterStatus(state, d) for d in MODE_DOFS[state.mode]]
        else:
            out.append(MasterStatus(state))
    return out


def test_every_master_status_has_exactly_one_state_word():
    statuses = every_master_status()
    assert len(statuses) == N_STATE_WORDS
    assert sorted((w.status for w in STATE_WORDS), key=repr) == sorted(statuses, key=repr)


@pytest.mark.parametrize(
    "word", STATE_WORDS, ids=lambda w: f"{w.status.state.value}-{w.status.manipulation}"
)
def test_state_word_round_trip(word):
    byte = encode(word)
    assert byte >> 5 == STATE_TAG
    assert decode(byte) == word
    assert byte & 0x1F == word.payload


@given(st.sampled_from(list(Dof)).flatmap(lambda d: st.tuples(st.just(d), st.integers(*LEVELS[d]))))
def test_value_word_round_trip(dof_level):
    dof, level = dof_level
    word = ValueWord(dof, level)
    byte = encode(word)
    assert 0 <= byte < STATE_TAG << 5
    assert decode(byte) == word
    assert word.value == level * STEP[dof]
    assert quantize(dof, word.value) == level  # the quantized displacement round-trips


def test_all_256_bytes_decode_to_one_defined_thing():
    kinds = {"state": 0, "value": 0, "invalid": 0}
    for byte in range(256):
        word = decode(byte)
        if isinstance(word, InvalidWord):
            kinds["invalid"] += 1
            assert word.byte == byte and word.reason
        else:
            kinds["state" if isinstance(word, StateWord) else "value"] += 1
            assert encode(word) == byte  # decode is the exact inverse of encode
    assert kinds == {"state": N_STATE_WORDS, "value": N_VALUE_WORDS, "invalid": N_INVALID}


def test_blank_and_stuck_line_bytes_are_invalid():
    assert isinstance(decode(0x00), InvalidWord)
    assert isinstance(decode(0xFF), InvalidWord)


def test_reserved_payloads_are_invalid():
    for tag in range(7):
        assert isinstance(decode(tag << 5), InvalidWord), tag  # payload 0 reserved
    for level in range(-15, 0):  # a pushed trigger
        assert isinstance(decode((6 << 5) | (level + 16)), InvalidWord), level
    for payload in range(N_STATE_WORDS, 32):
        assert isinstance(decode((STATE_TAG << 5) | payload), InvalidWord), payload


def test_value_tag_names_the_dof_whatever_came_before():
    # Each byte is self-describing: decoding needs no context.
    assert decode(0b000_10001) == ValueWord(Dof.XR, 1)
    assert decode(0b001_01111) == ValueWord(Dof.XT, -1)
    assert decode(0b110_11111) == ValueWord(Dof.PG, 15)
    assert decode(0b111_00000) == StateWord(MasterStatus())


@given(st.sampled_from(list(Dof)), st.floats(-1.0, 1.0))
def test_quantize_is_nearest_level(dof, fraction):
    lo, hi = LEVELS[dof]
    value = fraction * max(-lo, hi) * STEP[dof]
    if not lo * STEP[dof] - STEP[dof] / 2 < value < hi * STEP[dof] + STEP[dof] / 2:
        with pytest.raises(CodecError):
            quantize(dof, value)
        return
    level = quantize(dof, value)
    assert lo <= level <= hi
    assert abs(value - dequantize(dof, level)) <= STEP[dof] / 2


def test_quantize_rounds_halves_away_from_zero():
    assert quantize(Dof.XT, 0.5) == 1
    assert quantize(Dof.XT, -0.5) == -1
    assert quantize(Dof.XR, 3.0) == 2  # 1.5 steps of 2 deg
    assert quantize(Dof.XR, -1.0) == -1
    assert quantize(Dof.PG, 0.0) == 0


@pytest.mark.parametrize(
    "dof, value",
    [(Dof.XT, 15.5), (Dof.XT, -15.5), (Dof.XR, 31.0), (Dof.PG, -0.5), (Dof.YT, math.nan)],
)
def test_quantize_rejects_out_of_range(dof, value):
    with pytest.raises(CodecError, match=dof.value):
        quantize(dof, value)


@pytest.mark.parametrize("byte", [-1, 256, 1.0, "a"])
def test_decode_rejects_non_bytes(byte):
    with pytest.raises(CodecError):
        decode(byte)


@pytest.mark.parametrize("dof, level", [(Dof.XR, 16), (Dof.XR, -16), (Dof.PG, -1)])
def test_value_word_rejects_levels_outside_range(dof, level):
    with pytest.raises(CodecError, match="outside"):
        ValueWord(dof, level)


def test_state_word_for_status_without_word_is_an_error():
    # A MasterStatus always has a word; a stranger object does not.
    with pytest.raises(CodecError):
        encode(object())  # type: ignore[arg-type]


def test_protocol_md_state_table_matches_codec():
    rows = re.findall(
        r"^\| 0x([0-9A-F]{2}) \| (\d+) \| (\w+) \| (\w+|—) \|$", PROTOCOL_MD.read_text(), re.M
    )
    assert len(rows) == N_STATE_WORDS
    for hexbyte, payload, state, dof in rows:
        word = decode(int(hexbyte, 16))
        assert isinstance(word, StateWord)
        assert word.payload == int(payload)
        assert word.status.state.value == state
        assert (word.status.manipulation.value if word.status.manipulation else "—") == dof


def test_protocol_md_dof_table_matches_codec():
    text = PROTOCOL_MD.read_text()
    for dof in Dof:
        lo, hi = LEVELS[dof]
        row = f"| {dof.value} | {list(Dof).index(dof)} | {STEP[dof]:g} {dof.unit} | {lo}..{hi} |"
        assert row in text, row
