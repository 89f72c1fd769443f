"""The report folder: every table number comes from results.json, figures exist, HTML parses."""

import json
import math
from html.parser import HTMLParser
from pathlib import Path

import pytest

pytest.importorskip("matplotlib", reason="reports need matplotlib (extra 'plots')")

from handyman.apps import experiments
from handyman.apps.experiments import (
    EvalConfig,
    Sweep,
    check_targets,
    compare_with_thesis,
    run_experiments,
)
from handyman.apps.report import Page, format_value, lookup, provenance, write_eval_report


class PageParser(HTMLParser):
    """Collects table cells (with their data-key) and image sources."""

    def __init__(self):
        super().__init__()
        self.cells = []  # (attrs, text) of every <td>
        self.images = []
        self.links = []
        self._cell = None

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "td":
            self._cell = [attrs, ""]
        elif tag == "img":
            self.images.append(attrs["src"])
        elif tag == "a":
            self.links.append(attrs["href"])

    def handle_data(self, data):
        if self._cell is not None:
            self._cell[1] += data

    def handle_endtag(self, tag):
        if tag == "td" and self._cell is not None:
            self.cells.append(tuple(self._cell))
            self._cell = None


def check_report(folder: Path) -> dict:
    """Assert the folder's index.html agrees with its results.json; returns the results."""
    text = (folder / "index.html").read_text(encoding="utf-8")
    results = json.loads((folder / "results.json").read_text(encoding="utf-8"))
    parser = PageParser()
    parser.feed(text)
    assert parser.cells, "no table cells"
    for attrs, content in parser.cells:
        if "data-key" in attrs:
            value = lookup(results, attrs["data-key"])
            assert content == format_value(value, int(attrs["data-digits"])), attrs["data-key"]
        else:  # a cell not looked up must not show a number
            assert not any(ch.isdigit() for ch in content), content
    for src in parser.images + [h for h in parser.links if "://" not in h]:
        assert (folder / src).is_file(), src
        assert not Path(src).is_absolute()
    assert any(src.endswith(".png") for src in parser.images)
    return results


def test_format_value_and_lookup():
    assert format_value(None) == "–"
    assert format_value(True) == "yes" and format_value(False) == "no"
    assert format_value(3) == "3" and format_value(2.345, 1) == "2.3"
    assert format_value(-0.3, 0) == "0" and format_value(-0.6, 0) == "-1"  # never "-0"
    assert format_value("x") == "x"
    data = {"a": [{"b": 1.5}], "c": {"d": "e"}}
    assert lookup(data, "a.0.b") == 1.5 and lookup(data, "c.d") == "e"
    with pytest.raises(KeyError):
        lookup(data, "c.x")


def test_page_cells_escape_and_carry_their_key():
    page = Page("t <1>", {"x": {"y": 0.125}, "s": "<b>"})
    page.table(["h"], [["row", page.cell("x.y", 2), page.cell("s")]])
    html = page.render()
    assert '<td data-key="x.y" data-digits="2">0.12</td>' in html  # round half to even
    assert "&lt;b&gt;" in html and "<b>" not in html.split("<style>")[0]
    assert "<title>t &lt;1&gt;</title>" in html


def test_provenance_records_the_command_and_versions():
    p = provenance(["eval", "--subjects", "2"])
    assert p["command"] == "handyman eval --subjects 2"
    assert {"handyman", "python", "numpy"} <= set(p["versions"])


EVERYDAY = str(Path(__file__).parent / "data" / "scenarios" / "everyday-small.toml")


def test_eval_report(tmp_path, monkeypatch):
    # a sweep of two speeds keeps the report's test small; the sections are the same
    monkeypatch.setitem(
        experiments.SWEEPS, "quick", Sweep((30.0, 150.0), (30.0,), all_modes=False, repetitions=2)
    )
    config = EvalConfig(
        subjects=(0,), trials=1, modes=(3,), seed=7, everyday=EVERYDAY, everyday_minutes=0.2
    )
    experiment = run_experiments(config)
    results = {"provenance": provenance(["eval"]), "config": config.as_dict(), **experiment.results}
    results["claims"] = compare_with_thesis(results)
    results["targets"] = check_targets(results)
    experiment.results = results
    index = write_eval_report(tmp_path, experiment)
    assert index == tmp_path / "index.html"
    got = check_report(tmp_path)
    assert got["config"]["seed"] == 7 and got["provenance"]["command"] == "handyman eval"
    for m in ("XR", "XT", "YR", "YT", "ZR", "ZT", "PG"):
        assert (tmp_path / f"fig-{m}.png").stat().st_size > 10_000
    # no NaN or infinity anywhere (results.json is strict JSON)
    text = (tmp_path / "results.json").read_text()
    json.loads(text, parse_constant=lambda c: pytest.fail(f"non-finite {c}"))
    assert all(math.isfinite(v) for v in got["latency"]["fuzzy"].values())
    html = index.read_text()
    for claim in got["claims"]:
        assert f'class="{claim["verdict"]}"' in html
    # the ground-truth sections, with the subject set named
    for anchor in ("targets", "following", "sweep", "sessions", "everyday"):
        assert f'id="{anchor}"' in html, anchor
    assert (tmp_path / "sweep.png").stat().st_size > 10_000
    assert f"{got['config']['subject_set']} subjects 0" in html
    assert 'data-key="sweep.by_speed.XT.fuzzy.recall.1"' in html
    assert 'data-key="targets.0.verdict"' in html
    summary = (tmp_path / "summary.md").read_text()
    for text in ("Speed sweep (quick", "strokes followed", "reaching every manipulation",
                 "Everyday movement (`everyday-small`", "| target |"):  # fmt: skip
        assert text in summary, text


def test_eval_report_says_when_everyday_movement_was_not_run(tmp_path):
    config = EvalConfig(subjects=(0,), trials=1, modes=(), sessions=False, sweep="off",
                        everyday="no-such-scenario")  # fmt: skip
    experiment = run_experiments(config)
    results = {"provenance": provenance(["eval"]), "config": config.as_dict(), **experiment.results}
    results["claims"] = compare_with_thesis(results)
    results["targets"] = check_targets(results)
    experiment.results = results
    html = write_eval_report(tmp_path, experiment).read_text()
    check_report(tmp_path)
    assert "Not run: no everyday-movement scenario" in html
    assert "Everyday movement: not run" in (tmp_path / "summary.md").read_text()
