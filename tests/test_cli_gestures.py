"""``handyman gestures`` (check, list, show, export-fis) and ``handyman recognize``."""

from __future__ import annotations

import csv
import itertools
import re
from pathlib import Path

import pytest

from _helpers import overlapping_library_text
from handyman.cli import main
from handyman.cli.recognize import COLUMNS
from handyman.edges.glove import write_recording
from handyman.edges.library import load_library
from handyman.sim.operator import simulate
from handyman.sim.scenarios import resolve_scenario

SHIPPED_FIS = Path(__file__).parents[1] / "src" / "handyman" / "data" / "fis" / "handyman.fis"
HEADER = ["t", "output", "gesture", "state", "XR", "XT", "YR", "YT", "ZR", "ZT", "PG"]


@pytest.fixture
def overlapping(tmp_path, library_text):
    """The shipped library with XT given XR's posture."""
    p = tmp_path / "overlap.toml"
    p.write_text(overlapping_library_text(library_text), encoding="utf-8")
    return p


def _rows(path: Path) -> list[list[str]]:
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.reader(f))


# ---------------------------------------------------------------------- gestures
def test_check_shipped_library(capsys):
    assert main(["gestures", "check"]) == 0
    out = capsys.readouterr().out
    assert "14 gestures" in out
    lines = out.splitlines()
    start = next(i for i, ln in enumerate(lines) if re.match(r"\s*1\s+standby", ln))
    assert [ln.split()[1] for ln in lines[start : start + 14]] == list(load_library().names)
    assert "largest among pairs sharing a state: 0.1028" in out
    assert out.rstrip().endswith("every prototype is recognised alone")


def test_check_fails_on_an_overlapping_library(capsys, overlapping):
    assert main(["gestures", "check", str(overlapping)]) == 1
    out = capsys.readouterr().out
    assert "FAIL: XR and XT can both fire at 1.0000 (> 0.15)" in out
    assert "grasp2, grasp3, grasp5, manipulation2" in out  # the states they share
    assert "FAIL: XT prototype" in out  # and XT's own prototype fires XR too


def test_check_threshold_option(capsys):
    assert main(["gestures", "check", "--threshold", "0.05"]) == 1
    assert "FAIL: standby and formation2" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["gestures", "check", "--threshold", "2"])


def test_check_reports_a_broken_file_as_one_line(capsys, tmp_path, library_text):
    p = tmp_path / "bad.toml"
    broken = library_text.replace(
        'PProx = "5"\n\n[gestures.formation2]', 'PProx = "6"\n\n[gestures.formation2]'
    )
    p.write_text(broken, encoding="utf-8")
    assert main(["gestures", "check", str(p)]) == 1
    err = capsys.readouterr().err.strip()
    line = broken[: broken.index('PProx = "6"')].count("\n") + 1
    assert err == (f"handyman: error: {p}:{line}: gestures.standby.posture.PProx: unknown label "
                   "'6' (labels: 5, 45, 90)")  # fmt: skip


def test_list_and_show(capsys):
    assert main(["gestures", "list"]) == 0
    out = capsys.readouterr().out
    assert re.search(r"^ 502  XT\s+manipulation\s+XT\s+\d+  G2 G3 G5 M2 M3 M5$", out, re.M)
    assert re.search(r"^ 516  standby\s+standby\s+-", out, re.M)
    assert main(["gestures", "show", "YT"]) == 0
    out = capsys.readouterr().out
    assert "YT: code 506, manipulation" in out
    assert "drives YT, displacement measured on P3" in out
    assert re.search(r"PProx\s+5\s+-> 57.61", out)
    assert re.search(r"RBase\s+don't care\s+-> 119.99", out)
    assert "still" not in out
    assert main(["gestures", "show", "grasp_pistol"]) == 0
    assert "  still (rate in the still set): IProx" in capsys.readouterr().out
    assert main(["gestures", "show", "XX"]) == 1
    assert "no gesture 'XX'" in capsys.readouterr().err


def test_export_fis_matches_the_shipped_file(capsys, tmp_path):
    out = tmp_path / "h.fis"
    assert main(["gestures", "export-fis", "--out", str(out)]) == 0
    assert out.read_bytes() == SHIPPED_FIS.read_bytes()
    assert main(["gestures", "export-fis"]) == 0
    assert capsys.readouterr().out == SHIPPED_FIS.read_text(encoding="utf-8")


# ---------------------------------------------------------------------- recognize
def test_recognize_a_virtual_operator_session(tmp_path, capsys):
    out = tmp_path / "frames.csv"
    assert main(["recognize", "sim://XT?subject=2&seed=1", "--out", str(out)]) == 0
    rows = _rows(out)
    assert rows[0] == [*HEADER, "ambiguous", "candidate", "held", "label"]
    assert tuple(rows[0][: len(COLUMNS)]) == COLUMNS
    body = rows[1:]
    names = {*load_library().names, "none"}
    assert {r[2] for r in body} <= names
    # The master runs: it reaches manipulation, and only XT (column 5) ever moves.
    assert {"standby", "formation3", "grasp3", "manipulation3"} <= {r[3] for r in body}
    # XT in grasp3 only while the guard holds it back (its dwell); passed on, it is obeyed
    held = [r for r in body if r[2] == "XT" and r[13] == "1"]
    assert held and all(r[3] == "grasp3" for r in held)
    assert all(r[3] == "manipulation3" for r in body if r[2] == "XT" and r[13] == "0")
    assert max(abs(float(r[5])) for r in body) > 5.0
    assert all(float(v) == 0.0 for r in body for i, v in enumerate(r[4:11]) if i != 1)
    assert sum(r[2] == "XT" for r in body) > 100
    assert {r[-1] for r in body} >= {"standby", "XT", "transition"}
    xt = [r for r in body if r[2] == "XT"]
    assert all(float(r[1]) == pytest.approx(502.0, abs=1e-9) for r in xt)
    t = [float(r[0]) for r in body]
    assert t == sorted(t)
    assert f"{len(body)} frames" in capsys.readouterr().err


def test_recognize_a_recording_with_either_engine(tmp_path):
    rec = simulate(resolve_scenario("ZR"), subject=4, seed=2, mode=3)
    path = tmp_path / "zr.csv"
    write_recording(path, rec)
    counts = {}
    for engine in ("fuzzy", "command"):
        out = tmp_path / f"{engine}.csv"
        assert main(["recognize", str(path), "--out", str(out), "--engine", engine]) == 0
        rows = _rows(out)[1:]
        assert len(rows) == len(rec.t)
        assert [r[-1] for r in rows] == list(rec.labels)
        counts[engine] = sum(r[2] == "ZR" for r in rows)
    assert counts["fuzzy"] > 0 and counts["command"] > 0


def test_recognize_debounce(tmp_path):
    outs = {}
    for k in ("0", "5"):
        out = tmp_path / f"k{k}.csv"
        assert (
            main(["recognize", "sim://session?subject=1", "--out", str(out), "--debounce", k]) == 0
        )
        outs[k] = _rows(out)[1:]
    # Runs of a reported gesture (its onsets): debouncing can only drop short ones, and it
    # costs the first K - 1 frames of each.
    runs = {
        k: sum(b[2] != "none" and a[2] != b[2] for a, b in itertools.pairwise(r))
        for k, r in outs.items()
    }
    frames = {k: sum(row[2] != "none" for row in r) for k, r in outs.items()}
    assert runs["5"] <= runs["0"] and frames["5"] < frames["0"]
    # Debouncing never invents a gesture: each reported one was the frame's candidate.
    assert all(r[2] in ("none", r[12]) for r in outs["5"])
    with pytest.raises(SystemExit):
        main(["recognize", "sim://XT", "--out", "x.csv", "--debounce", "-1"])


def test_recognize_help_describes_the_columns(capsys):
    with pytest.raises(SystemExit):
        main(["recognize", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "t,output,gesture,state,XR,XT,YR,YT,ZR,ZT,PG" in out
    assert "master state machine" in out


def test_recognize_bad_source_is_an_error(tmp_path, capsys):
    # A mistake in the source URL is an argument mistake: exit 2 (it was 1).
    assert main(["recognize", "sim://no-such-scenario", "--out", str(tmp_path / "o.csv")]) == 2
    assert "unknown scenario" in capsys.readouterr().err
    assert main(["recognize", str(tmp_path / "missing.csv"), "--out", str(tmp_path / "o.csv")]) == 1
    assert "no such file" in capsys.readouterr().err


def test_recognize_keeps_the_frames_read_before_ctrl_c(tmp_path, monkeypatch):
    """A live source stopped with Ctrl-C: every frame read so far is written."""
    rec = simulate(resolve_scenario("XR"), subject=0, seed=0, mode=3)
    n_read = 100

    class Interrupted:
        rate, sensors = rec.rate, rec.sensors

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def __iter__(self):
            yield from list(rec.frames())[:n_read]
            raise KeyboardInterrupt

    monkeypatch.setattr("handyman.edges.glove.open_glove", lambda url, paced=False: Interrupted())
    out = tmp_path / "live.csv"
    assert main(["recognize", "serial:///dev/null", "--out", str(out)]) == 130
    assert len(_rows(out)) == 1 + n_read
