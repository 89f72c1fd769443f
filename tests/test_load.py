"""Load, shortened: master and slave at full speed over UDP on 127.0.0.1, no datagram lost,
memory flat. ``benchmarks/bench_load.py`` runs the same for a million frames."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent.parent / "benchmarks"))
from bench_load import run

FRAMES = 30_000


@pytest.mark.slow
def test_full_speed_session_loses_nothing_and_memory_stays_flat(tmp_path):
    r = run(FRAMES, tmp_path, sample_every=0.2)
    assert (r["frames"], r["sent"], r["send_errors"]) == (FRAMES, FRAMES, 0)
    assert (r["received"], r["invalid"]) == (FRAMES, 0)
    assert r["samples"] >= 5
    for side in ("master", "slave"):
        m = r[side]
        # Flat after start-up: under 1 MiB over the second half (15 000 frames), so a
        # leak of 70 bytes a frame or more fails.
        assert m["second_half_growth_kib"] < 1024, (side, m)
