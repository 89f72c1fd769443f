"""``handyman coach`` on sim://, ``recognize --explain`` output, the report's missed frames."""

import argparse
import csv
import io
import json
import os
import re
import shutil

import pytest

from _helpers import short_scenario
from handyman.cli import main
from handyman.cli.coach import _coach, _tasks
from handyman.edges.library import load_library

LIB = load_library()

# A short practice: open hand, formation, grasp, a few X translations.
SCENARIO = short_scenario("short practice for the tests", [("XT", 4)])


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    path = tmp_path_factory.mktemp("coach") / "practice.toml"
    path.write_text(SCENARIO)
    return str(path)


def test_one_gesture_refreshes_at_the_display_rate_and_summarises(capsys, scenario):
    code = main(
        ["coach", "--glove", f"sim://{scenario}", "--gesture", "@grasp", "--duration", "3",
         "--rate", "2", "--speed", "0"]
    )  # fmt: skip
    out = capsys.readouterr().out
    assert code == 0
    blocks = out.split("\n\n")
    heads = [b.splitlines()[1] for b in blocks if b.startswith("practising grasp3")]
    # 3 s of glove time at 2 refreshes per second: t = 0, 0.5, ..., 2.5
    assert [h.split("t")[-1].split()[0] for h in heads] == ["0.00", "0.50", "1.00", "1.50",
                                                           "2.00", "2.50"]  # fmt: skip
    assert all(h.startswith("target grasp3 in formation3") for h in heads)
    assert "\x1b[" not in out  # no terminal control codes into a pipe
    summary = out[out.index("summary:\n") :].splitlines()
    assert summary[2].split()[:2] == ["grasp3", "0/1"]  # the operator is not there yet at 3 s
    assert summary[-1] == "achieved 0 of 1 tasks"


def test_scenario_mode_follows_the_steps_and_ends_by_itself(capsys, scenario):
    code = main(["coach", "--glove", f"sim://{scenario}", "--scenario", scenario, "--speed", "0"])
    out = capsys.readouterr().out
    assert code == 0
    steps = {line.split(":")[0] for line in out.splitlines() if line.startswith("step ")}
    assert steps == {"step 1/4", "step 2/4", "step 3/4", "step 4/4"}
    summary = out[out.index("summary:\n") :].splitlines()
    rows = {line.split()[0]: line.split() for line in summary[2:-1]}
    assert list(rows) == ["standby", "formation3", "grasp3", "XT"]
    assert all(r[1] == "1/1" for r in rows.values())
    assert summary[-1] == "achieved 4 of 4 tasks"


def test_a_terminal_is_redrawn_in_place(scenario):
    class Terminal(io.StringIO):
        def isatty(self):
            return True

    args = argparse.Namespace(
        glove=f"sim://{scenario}", gesture="standby", scenario=None, mode=3, state=None,
        rate=5.0, duration=1.0, hold=0.5, step_time=15.0, speed=0.0,
    )  # fmt: skip
    out = Terminal()
    assert _coach(args, LIB, _tasks(args, LIB), out) == 0
    text = out.getvalue()
    parts = re.split(r"\x1b\[(\d+)F\x1b\[J", text[: text.index("summary:")])
    blocks, ups = parts[::2], [int(k) for k in parts[1::2]]
    assert len(blocks) == 5  # 5 refreshes in 1 s; each after the first redraws the last
    assert ups == [b.count("\n") for b in blocks[:-1]]  # up by exactly the block's lines
    assert all(b.startswith("practising standby\n") for b in blocks)


def test_a_narrow_terminal_gets_lines_that_fit(scenario, monkeypatch):
    """The display's lines are wider than 80 columns; on a terminal they are cut to its
    width, or they would wrap and the in-place redraw would move up too few rows."""

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    monkeypatch.setattr(shutil, "get_terminal_size", lambda *a: os.terminal_size((60, 24)))
    args = argparse.Namespace(
        glove=f"sim://{scenario}", gesture="XT", scenario=None, mode=3, state=None,
        rate=5.0, duration=1.0, hold=0.5, step_time=15.0, speed=0.0,
    )  # fmt: skip
    out = Terminal()
    assert _coach(args, LIB, _tasks(args, LIB), out) == 0
    live = re.sub(r"\x1b\[\d+F\x1b\[J", "\n", out.getvalue()[: out.getvalue().index("summary:")])
    assert max(len(line) for line in live.splitlines()) == 59


def test_unknown_gesture_and_missing_arguments(capsys):
    assert main(["coach", "--glove", "sim://XT", "--gesture", "XX"]) == 1
    err = capsys.readouterr().err
    assert "no gesture 'XX' (gestures: standby, formation2" in err and "Traceback" not in err
    with pytest.raises(SystemExit) as exc:
        main(["coach", "--gesture", "XT"])
    assert exc.value.code == 2
    assert "give --glove URL" in capsys.readouterr().err


def test_list_describes_every_gesture(capsys):
    assert main(["coach", "--list"]) == 0
    out = capsys.readouterr().out
    titles = [line.split()[0] for line in out.splitlines() if not line.startswith(" ")]
    assert titles == list(LIB.names)
    assert "  posture: TBase 45 (91–194), TProx 45 (111–210), IBase 45 (53–182), IProx 5 " in out


def test_recognize_explain_writes_the_missed_frames(tmp_path, capsys):
    out = tmp_path / "frames.csv"
    # subject 3's thumb proximal rests just beyond standby's "5" set at the session's end
    assert main(["recognize", "sim://session?subject=3", "--out", str(out), "--explain"]) == 0
    assert "explained in" in capsys.readouterr().err
    rows = list(csv.DictReader(io.StringIO(out.read_text())))
    text = (tmp_path / "frames.explain.jsonl").read_text()
    lines = [json.loads(x) for x in text.splitlines()]
    assert lines
    static = {n for n, g in LIB.gestures.items() if g.is_static}
    missed = [i for i, r in enumerate(rows) if r["label"] in static and r["gesture"] != r["label"]]
    assert [x["frame"] for x in lines if x["target"] in static] == missed
    for x in lines:
        row = rows[x["frame"]]
        assert x["target"] == x["label"] == row["label"] and x["t"] == float(row["t"])
        assert x["gesture"] is None if row["gesture"] == "none" else x["gesture"] == row["gesture"]
        assert x["recognised"] == (None if row["candidate"] == "none" else row["candidate"])
        prev = rows[x["frame"] - 1]["state"] if x["frame"] else "standby"
        assert x["state"] == prev  # the state the recogniser saw
        assert not x["achieved"] and x["hints"] and x["worst"]
        assert {j["joint"] for j in x["joints"]} == set(LIB.gestures[x["target"]].posture)


def test_recognize_explain_all_with_a_target(tmp_path, capsys):
    short = tmp_path / "short.toml"
    short.write_text(
        '[[steps]]\ngesture = "standby"\nhold = 0.5\n'
        '[[steps]]\ngesture = "@formation"\nhold = 0.5\n'
    )
    path = tmp_path / "e.jsonl"
    assert main(["recognize", f"sim://{short}", "--out", "-", "--explain", "all", "--target",
                 "formation3", "--explain-out", str(path)]) == 0  # fmt: skip
    rows = list(csv.DictReader(io.StringIO(capsys.readouterr().out)))
    lines = [json.loads(x) for x in path.read_text().splitlines()]
    assert [x["frame"] for x in lines] == list(range(len(rows)))  # every frame
    assert {x["target"] for x in lines} == {"formation3"}
    assert [x["achieved"] for x in lines] == [r["candidate"] == "formation3" for r in rows]
    assert any(x["achieved"] for x in lines) and not all(x["achieved"] for x in lines)


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--explain", "--engine", "command"], "--explain explains the fuzzy recogniser"),
        (["--explain"], "give --explain-out"),
        (["--target", "XT"], "go with --explain"),
    ],
)
def test_recognize_explain_usage_errors(capsys, extra, message):
    with pytest.raises(SystemExit) as exc:
        main(["recognize", "sim://XT", "--out", "-", *extra])
    assert exc.value.code == 2 and message in capsys.readouterr().err


def test_report_section_of_missed_frames():
    pytest.importorskip("matplotlib", reason="reports need matplotlib (extra 'plots')")
    from handyman.apps.demo import MISSED_SHOWN, missed_frames
    from handyman.apps.experiments import session_counted, trace_master
    from handyman.apps.report import Page, format_value, lookup
    from handyman.apps.report.demo_page import _missed_section
    from handyman.core.recognizers import make_recognizer
    from handyman.edges.glove import open_glove
    from handyman.edges.glove.recording import Recording
    from test_report import PageParser

    with open_glove("sim://session?subject=3", paced=False) as src:
        rec = Recording.from_frames(list(src), rate=src.rate)
    trace = trace_master(rec, make_recognizer("fuzzy", LIB), LIB)
    missed = missed_frames(trace, LIB)
    results = json.loads(json.dumps({"missed": missed}, allow_nan=False))
    got = [g or "" for g in trace.gestures]
    counted = session_counted(trace, LIB)
    assert missed["missed"] == sum(
        1 for c, lbl, g in zip(counted, trace.labels, got, strict=True) if c and g != lbl
    )
    assert missed["missed"] == sum(missed["by_gesture"].values())
    # the longest spans are shown: those left out are no longer than the shortest shown
    shown = [s["frames"] for s in missed["shown"]]
    assert len(shown) == min(missed["spans"], MISSED_SHOWN)
    assert 0 <= missed["missed"] - sum(shown) <= (missed["spans"] - len(shown)) * min(shown)
    # subject 3's longest miss: the pistol grasp entered while the index still settles
    span = max(missed["shown"], key=lambda s: s["frames"])
    assert span["expected"] == "grasp_pistol" and span["worst"] == "D_IProx"
    assert span["hint"].startswith("D_IProx -") and "hold index proximal still" in span["hint"]
    assert span["frames"] == missed["by_gesture"]["grasp_pistol"]
    page = Page("t", results)
    _missed_section(page, results)
    parser = PageParser()
    parser.feed(page.render())
    keys = [a["data-key"] for a, _ in parser.cells]
    i = missed["shown"].index(span)
    assert f"missed.shown.{i}.hint" in keys and "missed.by_gesture.grasp_pistol" in keys
    for attrs, content in parser.cells:
        assert content == format_value(
            lookup(results, attrs["data-key"]), int(attrs["data-digits"])
        )


def test_the_finger_mode_follows_a_sim_url(capsys, scenario):
    from handyman.cli.coach import sim_mode

    assert [sim_mode(u) for u in ("sim://XT?mode=2", "sim://XT", "replay://r.csv")] == [2, 3, 3]
    assert (
        main(
            ["coach", "--glove", f"sim://{scenario}?mode=2", "--scenario", scenario, "--speed", "0"]
        )
        == 0
    )
    out = capsys.readouterr().out
    summary = out[out.index("summary:\n") :].splitlines()
    assert [line.split()[0] for line in summary[2:-1]] == ["standby", "formation2", "grasp2", "XT"]
    assert "target XT in grasp2" in out and summary[-1] == "achieved 4 of 4 tasks"
