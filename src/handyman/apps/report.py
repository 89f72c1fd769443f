"""Reports people can look at: a folder with ``index.html``, PNG figures and ``results.json``.

The page opens from disk (figures are referenced relatively, the style sheet is inline)
and every number it shows comes from ``results.json``: table cells are rendered from the
results by key (``<td data-key="a.b.c">``), so the two cannot disagree
(``tests/test_report.py`` and ``tests/test_demo.py`` check it).

Figures follow the thesis's chapter 4: per frame, the task position of every DoF on one
plot with the intended (dominant) axis drawn bold, and which manipulation gesture was
recognised; fuzzy and the command algorithm side by side on the same frames. The demo
report adds the gesture and master/slave state per frame, the slave's task position and
the simulated hand's snapshots.

Needs matplotlib (extra ``plots``), imported when a figure is drawn.
"""

from __future__ import annotations

import html
import json
import platform
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import __version__
from ..errors import HandymanError
from .evaluation import DOF_NAMES

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from numpy.typing import NDArray

    from .demo import DemoRun
    from .experiments import ExperimentResults, Trace

__all__ = [
    "DOF_COLORS",
    "Page",
    "format_value",
    "lookup",
    "markdown_summary",
    "new_figure",
    "plot_gestures",
    "plot_states",
    "plot_task",
    "provenance",
    "save_figure",
    "write_demo_report",
    "write_eval_report",
    "write_json",
]

#: One colour per DoF in every figure.
DOF_COLORS: Mapping[str, str] = {
    "XR": "#1f77b4",
    "XT": "#ff7f0e",
    "YR": "#2ca02c",
    "YT": "#d62728",
    "ZR": "#9467bd",
    "ZT": "#8c564b",
    "PG": "#e377c2",
}
_ENGINE_LABEL = {"fuzzy": "fuzzy logic", "command": "command algorithm"}
_MISSING = "–"

_CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; margin: 2em auto;
       max-width: 1150px; padding: 0 1em; color: #222; line-height: 1.45; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; }
h2 { margin-top: 1.8em; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.55em; vertical-align: top; }
thead th { background: #f3f3f3; } td { text-align: right; font-variant-numeric: tabular-nums; }
td.text { text-align: left; }
th[scope=row] { text-align: left; font-weight: normal; background: #fafafa; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { font-size: 0.9em; color: #555; }
.agrees, .partly, .differs { text-align: left; }
.agrees { color: #1a7f37; font-weight: bold; } .partly { color: #9a6700; font-weight: bold; }
.differs { color: #cf222e; font-weight: bold; }
.row { display: flex; flex-wrap: wrap; gap: 1em; } .row figure { flex: 1 1 45%; margin: 0; }
.snaps { display: flex; flex-wrap: wrap; gap: 0.8em; } .snaps figure { width: 260px; margin: 0; }
code, pre { background: #f6f8fa; padding: 0.1em 0.3em; } pre { padding: 0.6em; overflow-x: auto; }
.meta { color: #555; font-size: 0.9em; }
"""


def format_value(value: Any, digits: int = 2) -> str:
    """How a value from ``results.json`` appears in a table cell."""
    if value is None:
        return _MISSING
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def lookup(results: Mapping[str, Any] | Sequence[Any], key: str) -> Any:
    """The value at a dotted ``key`` (list positions as integers): ``"a.0.b"``."""
    node: Any = results
    for part in key.split("."):
        node = node[int(part)] if isinstance(node, list) else node[part]
    return node


def provenance(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Command line, package versions and time, for ``results.json``."""
    versions = {"handyman": __version__, "python": platform.python_version()}
    for name in ("numpy", "matplotlib", "mujoco", "scipy", "numba"):
        mod = sys.modules.get(name)
        if mod is None:
            try:
                mod = __import__(name)
            except ImportError:
                continue
        versions[name] = str(getattr(mod, "__version__", "?"))
    return {
        "command": " ".join(["handyman", *(argv if argv is not None else sys.argv[1:])]),
        "versions": versions,
        "platform": platform.platform(),
        "created": datetime.now(UTC).isoformat(timespec="seconds"),
    }


def write_json(path: Path, results: Mapping[str, Any]) -> None:
    """Write ``results`` as indented JSON (NaN is not JSON: it is refused)."""
    path.write_text(json.dumps(results, indent=1, allow_nan=False) + "\n", encoding="utf-8")


# -- HTML --------------------------------------------------------------------------------


@dataclass
class Page:
    """An HTML page whose numbers are looked up in ``results``.

    Attributes:
        title: the page title.
        results: the ``results.json`` content.
    """

    title: str
    results: Mapping[str, Any]
    _parts: list[str] = field(default_factory=list)

    def heading(self, text: str, level: int = 2, anchor: str | None = None) -> None:
        """A section heading."""
        ident = f' id="{html.escape(anchor)}"' if anchor else ""
        self._parts.append(f"<h{level}{ident}>{html.escape(text)}</h{level}>")

    def para(self, text: str, cls: str | None = None) -> None:
        """A paragraph of plain text."""
        c = f' class="{cls}"' if cls else ""
        self._parts.append(f"<p{c}>{html.escape(text)}</p>")

    def code(self, text: str) -> None:
        """A preformatted block (commands)."""
        self._parts.append(f"<pre><code>{html.escape(text)}</code></pre>")

    def raw(self, markup: str) -> None:
        """Markup built by the caller (already escaped)."""
        self._parts.append(markup)

    def cell(self, key: str, digits: int = 2, cls: str | None = None) -> str:
        """A ``<td>`` holding ``results[key]``, formatted with :func:`format_value`."""
        value = lookup(self.results, key)
        text = format_value(value, digits)
        klass = f' class="{cls}"' if cls else (' class="text"' if isinstance(value, str) else "")
        return (
            f'<td data-key="{html.escape(key)}" data-digits="{digits}"{klass}>'
            f"{html.escape(text)}</td>"
        )

    def table(self, header: Sequence[str], rows: Sequence[Sequence[str]]) -> None:
        """A table; each row is a label (first, plain text) followed by cells from
        :meth:`cell`."""
        head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
        body = []
        for row in rows:
            label, *cells = row
            body.append(f'<tr><th scope="row">{html.escape(label)}</th>{"".join(cells)}</tr>')
        self._parts.append(
            f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"
        )

    def figure(self, src: str, caption: str, alt: str | None = None) -> None:
        """An image in the report folder, referenced relatively."""
        self._parts.append(
            f'<figure><img src="{html.escape(src)}" alt="{html.escape(alt or caption)}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>"
        )

    def figures(self, items: Sequence[tuple[str, str]]) -> None:
        """Images side by side: (src, caption) pairs."""
        cells = "".join(
            f'<figure><img src="{html.escape(src)}" alt="{html.escape(caption)}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>"
            for src, caption in items
        )
        self._parts.append(f'<div class="row">{cells}</div>')

    def render(self) -> str:
        """The whole document."""
        return (
            '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
            f"<title>{html.escape(self.title)}</title><style>{_CSS}</style></head><body>"
            f"<h1>{html.escape(self.title)}</h1>" + "\n".join(self._parts) + "</body></html>\n"
        )


# -- figures -----------------------------------------------------------------------------


def new_figure(width: float, height: float) -> Figure:
    """A matplotlib figure on the Agg canvas (no pyplot, no display)."""
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError:
        raise HandymanError("reports need matplotlib: pip install 'handyman[plots]'") from None
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig: Figure, path: Path) -> str:
    """Save as PNG; returns the file name (for a relative link)."""
    fig.savefig(path, dpi=90)
    return path.name


def plot_task(
    ax: Axes,
    t: NDArray[np.float64],
    task: NDArray[np.float64],
    *,
    intended: str | None = None,
    title: str | None = None,
    dofs: Sequence[str] = DOF_NAMES,
    legend: bool = True,
) -> None:
    """Every DoF's task position over time on one axis, the intended DoF bold; the legend
    goes to the right of the axis."""
    for i, d in enumerate(dofs):
        bold = d == intended
        ax.plot(
            t,
            task[:, i],
            color=DOF_COLORS[d],
            lw=2.4 if bold else 1.1,
            zorder=3 if bold else 2,
            label=f"{d} (intended)" if bold else d,
        )
    ax.axhline(0.0, color="#999", lw=0.6, zorder=1)
    ax.set_ylabel("task position (deg / mm)")
    ax.grid(alpha=0.3)
    if legend:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small", frameon=False)
    if title:
        ax.set_title(title, fontsize="medium", loc="left")


def plot_gestures(
    ax: Axes, t: NDArray[np.float64], gestures: Sequence[str | None], names: Sequence[str]
) -> None:
    """Which gesture was recognised on each frame (one row per name)."""
    row = {n: i for i, n in enumerate(names)}
    idx = np.array([row.get(g, -1) if g is not None else -1 for g in gestures])
    for i, n in enumerate(names):
        m = idx == i
        if m.any():
            ax.scatter(
                t[m], np.full(int(m.sum()), i), s=4, marker="|", color=DOF_COLORS.get(n, "#444")
            )
    ax.set_yticks(range(len(names)), list(names), fontsize="x-small")
    ax.set_ylim(-0.6, len(names) - 0.4)
    ax.grid(alpha=0.3, axis="x")


def plot_states(
    ax: Axes,
    t: NDArray[np.float64],
    series: Mapping[str, Sequence[str]],
    order: Sequence[str],
) -> None:
    """State names over time as step lines, one series per entry (master, slave)."""
    row = {n: i for i, n in enumerate(order)}
    styles = [("#1f4e79", 2.6, "-"), ("#e07b00", 1.4, "--")]
    for (name, states), (color, lw, ls) in zip(series.items(), styles, strict=False):
        y = np.array([row[s] for s in states], dtype=float)
        ax.step(t, y, where="post", color=color, lw=lw, ls=ls, label=name)
    ax.set_yticks(range(len(order)), list(order), fontsize="x-small")
    ax.set_ylim(-0.6, len(order) - 0.4)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize="x-small")


def _thesis_figure(
    path: Path, manipulation: str, traces: Mapping[str, Trace], names: Sequence[str]
) -> str:
    engines = list(traces)
    fig = new_figure(6.2 * len(engines), 6.0)
    axes = fig.subplots(
        2, len(engines), squeeze=False, sharex="col", gridspec_kw={"height_ratios": [2.2, 1]}
    )
    lo = min(float(tr.sent.min()) for tr in traces.values())
    hi = max(float(tr.sent.max()) for tr in traces.values())
    pad = 0.08 * max(hi - lo, 1.0)
    for j, engine in enumerate(engines):
        tr = traces[engine]
        plot_task(
            axes[0, j],
            tr.t,
            tr.sent,
            intended=manipulation,
            title=f"{manipulation} using {_ENGINE_LABEL.get(engine, engine)}",
            legend=j == len(engines) - 1,
        )
        axes[0, j].set_ylim(lo - pad, hi + pad)
        plot_gestures(axes[1, j], tr.t, tr.gestures, names)
        axes[1, j].set_xlabel("time (s)")
        axes[1, j].set_ylabel("recognised")
    return save_figure(fig, path)


def _bars(
    path: Path,
    summary: Mapping[str, Any],
    mode: str,
    key: str,
    ylabel: str,
    engines: Sequence[str],
    title: str,
) -> str:
    cells = summary[mode]
    types = list(cells)
    fig = new_figure(7.5, 3.2)
    ax = fig.add_subplot()
    width = 0.8 / max(len(engines), 1)
    for j, e in enumerate(engines):
        vals = [cells[m][e][key] or 0.0 for m in types]
        ax.bar(
            np.arange(len(types)) + (j - (len(engines) - 1) / 2) * width,
            vals,
            width,
            label=_ENGINE_LABEL.get(e, e),
            color=("#1f4e79", "#e07b00")[j % 2],
        )
    ax.set_xticks(range(len(types)), types)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize="medium")
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize="small")
    return save_figure(fig, path)


def _confusion_figure(path: Path, recognition: Mapping[str, Any]) -> str:
    engines = list(recognition["engines"])
    fig = new_figure(6.0 * len(engines), 5.4)
    axes = fig.subplots(1, len(engines), squeeze=False)
    for j, e in enumerate(engines):
        r = recognition["engines"][e]
        m = np.array(r["matrix"], dtype=float)
        share = m / np.maximum(m.sum(axis=1, keepdims=True), 1.0)
        ax = axes[0, j]
        ax.imshow(share, cmap="Blues", vmin=0, vmax=1)
        ax.set_xticks(range(len(r["predicted"])), r["predicted"], rotation=90, fontsize="x-small")
        ax.set_yticks(range(len(r["classes"])), r["classes"], fontsize="x-small")
        ax.set_xlabel("recognised")
        ax.set_ylabel("performed (label)")
        ax.set_title(f"{_ENGINE_LABEL.get(e, e)}: share of each row", fontsize="medium")
    return save_figure(fig, path)


def _sweep_figure(path: Path, sweep: Mapping[str, Any], engines: Sequence[str]) -> str:
    """Recall on moving frames against mean stroke speed, one panel per type: each
    engine pooled (solid) and its worse direction (dotted), the target band shaded."""
    speeds = np.asarray(sweep["speeds"], dtype=float)
    types = list(sweep["by_speed"])
    cols = min(4, len(types))
    rows = -(-len(types) // cols)
    fig = new_figure(3.3 * cols, 2.7 * rows + 0.6)
    axes = fig.subplots(rows, cols, squeeze=False, sharex=True, sharey=True)
    colors = ("#1f4e79", "#e07b00")
    for i, m in enumerate(types):
        ax = axes[i // cols, i % cols]
        for lo, hi, r in ((t["from"], t["to"], t["recall"]) for t in sweep["targets"]):
            ax.fill_between([lo, hi], 0, r, color="#cf222e", alpha=0.10, lw=0, label="below target")
            ax.hlines(r, lo, hi, color="#cf222e", lw=1.0, ls="--")

        def arr(values: Sequence[float | None]) -> Any:
            return np.array([np.nan if v is None else v for v in values])

        first = sweep["by_speed"][m][engines[0]]
        if "ceiling" in first:
            ax.plot(speeds, arr(first["ceiling"]), "-", color="#888888", lw=1.0,
                    label="the glove's ceiling (share of moving frames it shows)")  # fmt: skip
        for j, e in enumerate(engines):
            cols_e = sweep["by_speed"][m][e]
            c = colors[j % 2]
            name = _ENGINE_LABEL.get(e, e)
            ax.plot(speeds, arr(cols_e["recall"]), "o-", color=c, lw=1.8, ms=3.5,
                    label=f"{name}, moving frames")  # fmt: skip
            if "visible_recall" in cols_e:
                ax.plot(speeds, arr(cols_e["visible_recall"]), "s--", color=c, lw=1.2, ms=3,
                        label=f"{name}, visible frames")  # fmt: skip
        ax.set_xscale("log")
        ax.set_xticks(speeds, [f"{v:g}" for v in speeds], rotation=60, fontsize="x-small")
        ax.minorticks_off()
        ax.set_ylim(-0.02, 1.02)
        ax.set_title(m, fontsize="medium")
        ax.grid(alpha=0.3, which="both")
    for k in range(len(types), rows * cols):
        axes[k // cols, k % cols].set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("mean stroke speed (counts/s)")
    for ax in axes[:, 0]:
        ax.set_ylabel("recall")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    seen = dict(zip(labels, handles, strict=True))
    fig.legend(seen.values(), seen.keys(), loc="outside lower center", ncol=3, fontsize="small")
    fig.suptitle(
        "Recall on the frames where the manipulating joint moves (solid) and on those the "
        "glove already shows (dashed), by mean stroke speed: below the dashed target line "
        "misses it",
        fontsize="medium",
    )
    return save_figure(fig, path)


# -- the eval report ---------------------------------------------------------------------


def _regenerate(results: Mapping[str, Any]) -> str:
    return str(results["provenance"]["command"])


def _provenance_table(page: Page, *extra: list[str]) -> None:
    """The command, time, platform and versions a report was made with (``extra`` rows
    go after the platform)."""
    page.table(
        ["item", "value"],
        [
            ["command", page.cell("provenance.command")],
            ["created", page.cell("provenance.created")],
            ["platform", page.cell("provenance.platform")],
            *extra,
            *[
                [k, page.cell(f"provenance.versions.{k}")]
                for k in page.results["provenance"]["versions"]
            ],
        ],
    )


def write_eval_report(out: Path, experiment: ExperimentResults) -> Path:
    """Write ``index.html``, the figures and ``results.json`` of ``handyman eval``.

    ``experiment.results`` must carry ``provenance``, ``config`` and ``claims``, and may
    carry ``targets`` (:func:`handyman.apps.experiments.check_targets`). The page names the
    subject set; the sweep, following/entry, mixed-session and everyday-movement sections
    appear when their results are there. Returns the path of ``index.html``.
    """
    out.mkdir(parents=True, exist_ok=True)
    results = experiment.results
    write_json(out / "results.json", results)
    lib = experiment.library
    names = [n for n in lib.names if lib.gestures[n].motion is not None]
    engines = list(results["config"]["engines"])
    summary = results["manipulation"]["summary"]
    page = Page("handyman eval: the thesis's chapter 4 experiments, measured", results)
    cfg = results["config"]
    page.para(
        f"Virtual operator: {_subject_phrase(cfg)}, "
        f"{cfg['trials']} trial(s) each, seeds {cfg['seed']}..{cfg['seed'] + cfg['trials'] - 1}, "
        f"finger modes {', '.join(map(str, cfg['modes']))} and the pistol grip; recognisers "
        f"{', '.join(engines)} on the same recordings. Every number on this page is in "
        "results.json.",
        cls="meta",
    )
    if cfg.get("subject_note"):
        page.para(f"Note: {cfg['subject_note']}.", cls="differs")
    page.code(_regenerate(results))

    if results.get("targets"):
        page.heading("What a user needs, measured", anchor="targets")
        page.table(
            ["#", "target", "measured here", "verdict", "note"],
            [
                [
                    str(i + 1),
                    page.cell(f"targets.{i}.target"),
                    page.cell(f"targets.{i}.measured"),
                    page.cell(f"targets.{i}.verdict", cls=_TARGET_CLASS[t["verdict"]]),
                    page.cell(f"targets.{i}.note"),
                ]
                for i, t in enumerate(results["targets"])
            ],
        )

    page.heading("The thesis's claims beside our measurements", anchor="claims")
    rows = []
    for i, _ in enumerate(results["claims"]):
        base = f"claims.{i}"
        rows.append(
            [
                str(i + 1),
                page.cell(f"{base}.thesis"),
                page.cell(f"{base}.measured"),
                page.cell(f"{base}.verdict", cls=results["claims"][i]["verdict"]),
                page.cell(f"{base}.note"),
            ]
        )
    page.table(["#", "thesis", "measured here", "verdict", "where we differ, and why"], rows)

    page.heading("Task position per frame (thesis Figs. 4.1–4.6)", anchor="figures")
    page.para(
        "One trial per manipulation type (first subject, first trial, three-finger mode; "
        "the pistol grip in its own mode): the commanded task position of every DoF as sent "
        "on the link, the intended DoF bold; below, the manipulation gesture recognised on "
        "each frame. Left fuzzy logic, right the command algorithm, on the same frames."
    )
    for m in (
        x
        for x in ("XR", "XT", "YR", "YT", "ZR", "ZT", "PG")
        if (x, engines[0]) in experiment.examples
    ):
        traces = {e: experiment.examples[(m, e)] for e in engines if (m, e) in experiment.examples}
        src = _thesis_figure(out / f"fig-{m}.png", m, traces, names)
        page.figure(src, f"{m}: task position and recognised gesture per frame")

    for mode in summary:
        title = "pistol grip" if mode == "pistol" else f"{mode}-finger mode"
        page.heading(f"Metrics, {title}", anchor=f"mode-{mode}")
        tables = (
            (
                ["type / engine", "trials", "drift: trials", "while performing",
                 "entering the posture", "travel (deg/mm)", "peak", "frames with drift",
                 "other type recognised", "jitter (/s)", "dropouts (/s) first stroke", "later",
                 "recognised"],
                [("trials", 0), ("trials_with_drift", 0), ("trials_with_performing_drift", 0),
                 ("trials_with_entering_drift", 0), ("drift_total_sum", 1),
                 ("drift_peak_max", 1), ("drift_fraction", 3), ("unintended_recognition", 4),
                 ("jitter", 2), ("flicker_onset", 2), ("flicker_later", 2), ("recognised", 3)],
            ),
            (
                ["type / engine", "limit (deg/mm)", "entry offset", "ROM: mean peak",
                 "largest peak", "reach", "follow", "strokes", "stroke SD", "trial SD"],
                [("limit", 0), ("onset_offset", 1), ("rom_mean", 1), ("rom_peak", 1),
                 ("reach", 2), ("follow", 2), ("strokes", 1), ("stroke_sd", 2),
                 ("trial_sd", 2)],
            ),
        )  # fmt: skip
        for header, columns in tables:
            rows = []
            for m, per in summary[mode].items():
                for e in per:
                    k = f"manipulation.summary.{mode}.{m}.{e}"
                    rows.append([f"{m} {e}", *[page.cell(f"{k}.{c}", d) for c, d in columns]])
            page.table(header, rows)
        if mode != "pistol":
            drift = _bars(
                out / f"drift-{mode}.png",
                summary,
                mode,
                "drift_total_sum",
                "travel in unintended DoFs (deg/mm)",
                engines,
                f"Drift per trial, {title} (mean over trials)",
            )
            reach = _bars(
                out / f"reach-{mode}.png",
                summary,
                mode,
                "reach",
                "mean stroke peak / DoF limit",
                engines,
                f"Range of motion, {title}",
            )
            page.figures([(drift, f"Drift, {title}"), (reach, f"Range of motion, {title}")])
    page.para(
        "Drift: trials in which any DoF other than the intended one was commanded away from "
        "zero while the master held the object; 'while performing' counts only changes on "
        "frames labelled with the manipulation, 'entering' those while the hand moved from "
        "the grasp into the manipulation's posture; travel is the summed commanded movement "
        "of the unintended DoFs (mean per trial); frames with drift is the share of the "
        "manipulation's frames on which any unintended DoF is not zero; other type "
        "recognised: share of those frames recognised as another manipulation. Jitter: "
        "reversals of the commanded displacement per second of steady operator motion. "
        "Dropouts: the intended gesture lost per second of steady motion. Entry offset: the "
        "intended DoF's command before the first stroke. ROM: each stroke's peak command in "
        "the direction of motion; reach: mean peak over the DoF's limit; follow: mean stroke "
        "excursion (max − min) over the limit, how far the command followed the hand. SD: "
        "sample standard deviations of stroke peaks (within a trial) and of trial means "
        "(across trials, per subject). All means are over trials."
    )

    _following_section(page, summary, engines)
    if results.get("sweep"):
        _sweep_section(page, out, results["sweep"], engines)
    rec = results.get("recognition")
    if results.get("sessions"):
        _sessions_section(page, results["sessions"], engines)
    if rec:
        page.heading("Recognition over mixed sessions", anchor="recognition")
        page.para(
            f"The session scenario in modes {', '.join(map(str, cfg['modes']))}, closed loop "
            "(the recogniser sees the master's state). Frames between postures are not "
            "counted; a manipulation's frames count while its tested joints move."
        )
        header = ["gesture", *[f"{e} {w}" for e in engines for w in ("precision", "recall")]]
        rows = []
        first = rec["engines"][engines[0]]
        for g in first["classes"]:
            rows.append(
                [
                    g,
                    *[
                        page.cell(f"recognition.engines.{e}.{w}.{g}", 3)
                        for e in engines
                        for w in ("precision", "recall")
                    ],
                ]
            )
        rows.append(
            [
                "all (accuracy)",
                *[
                    c
                    for e in engines
                    for c in (
                        page.cell(f"recognition.engines.{e}.accuracy", 3),
                        page.cell(f"recognition.engines.{e}.frames"),
                    )
                ],
            ]
        )
        page.table(header, rows)
        page.figure(_confusion_figure(out / "confusion.png", rec), "Confusion matrices")

    _everyday_section(page, results.get("everyday") or {}, engines)
    page.heading("Everyday movements (NinaPro): false activations", anchor="ninapro")
    if results["ninapro"]:
        header = [
            "file",
            "minutes",
            *[
                f"{e} {k}"
                for e in engines
                for k in (
                    "formations",
                    "grasps",
                    "manipulations",
                    "commands /min",
                    "false onsets /min",
                    "longest unrecognised hold (s)",
                )
            ],
        ]
        rows = []
        for i, item in enumerate(results["ninapro"]):
            rows.append(
                [
                    Path(item["file"]).name,
                    page.cell(f"ninapro.{i}.{engines[0]}.minutes", 2),
                    *[
                        page.cell(f"ninapro.{i}.{e}.{k}", d)
                        for e in engines
                        for k, d in (
                            ("counts.formation", 0),
                            ("counts.grasp", 0),
                            ("counts.manipulation", 0),
                            ("per_minute.total", 2),
                            ("onsets.per_minute", 2),
                            ("longest_hold.seconds", 1),
                        )
                    ],
                ]
            )
        page.table(header, rows)
    else:
        page.para(
            "Not run: no recording given (handyman eval --ninapro FILE.mat ...). "
            "NinaPro data are not part of this repository."
        )

    page.heading("Link and latency", anchor="link")
    rows = [
        [
            label,
            page.cell(f"link.{k}.payload_bytes"),
            page.cell(f"link.{k}.payload_bps", 0),
            page.cell(f"link.{k}.wire_bps", 0),
        ]
        for label, k in (
            ("one byte per frame (ours)", "one_byte"),
            ("22 raw sensors, 8 bit", "raw_sensors_8bit"),
            ("22 joint angles, float32", "float32_angles"),
        )
    ]
    rows.append(
        [
            "thesis (2.1)",
            "<td>" + _MISSING + "</td>",
            page.cell("link.thesis_bps", 0),
            "<td>" + _MISSING + "</td>",
        ]
    )
    page.table(["stream", "bytes/frame", "payload bit/s", "wire bit/s (IPv4+UDP)"], rows)
    page.table(
        ["engine", "frames", "p50 (µs)", "p99 (µs)", "max (µs)"],
        [
            [
                e,
                page.cell(f"latency.{e}.samples"),
                page.cell(f"latency.{e}.p50_us", 1),
                page.cell(f"latency.{e}.p99_us", 1),
                page.cell(f"latency.{e}.max_us", 1),
            ]
            for e in results["latency"]
        ],
    )
    page.para(
        "Latency: a glove frame entering the master's per-frame path until its byte has "
        "left the UDP socket (127.0.0.1), over one session; the frame budget at 90 Hz is "
        "11.1 ms."
    )
    page.heading("Provenance", anchor="provenance")
    _provenance_table(page, ["elapsed (s)", page.cell("elapsed_s", 1)])
    (out / "summary.md").write_text(markdown_summary(results), encoding="utf-8")
    index = out / "index.html"
    index.write_text(page.render(), encoding="utf-8")
    return index


_TARGET_CLASS = {"met": "agrees", "not met": "differs", "not run": "partly"}


def _subject_phrase(cfg: Mapping[str, Any]) -> str:
    """``held-out subjects 4, 5`` (the set's name and its members)."""
    name = cfg.get("subject_set") or "given"
    return f"{name} subjects {', '.join(map(str, cfg['subjects']))}"


def _following_section(page: Page, summary: Mapping[str, Any], engines: Sequence[str]) -> None:
    """Follow per stroke and the entry offset, per mode, type and engine."""
    first = next(iter(next(iter(summary.values())).values()))
    if "follow_fraction" not in first[engines[0]]:
        return
    page.heading("Following each stroke, and the entry", anchor="following")
    page.para(
        "Against the operator's ground truth. Follow: per stroke, the change of the command "
        "sent (through the stroke and up to 0.3 s of hold after it) over gain × the change "
        "of the measured joint's glove count, clipped at the DoF's limits; a stroke is "
        "followed at >= 0.80. Saturated: strokes the limit left nothing to follow. Entry "
        "offset: the largest command of the intended DoF before the first stroke, in link "
        "quantizer steps (2 deg, 1 mm); at most 1 is clean. Recall on moving frames: share "
        "of the stroke frames on which the operator moves the tested joints at the motion "
        "floor or faster that are recognised as the manipulation."
    )
    columns = [
        ("follow_fraction", 2),
        ("follow_fraction_out", 2),
        ("follow_fraction_back", 2),
        ("follow_median", 2),
        ("strokes_measured", 0),
        ("strokes_saturated", 0),
        ("trials_saturated_before_first", 0),
        ("entry_offset_steps", 1),
        ("entry_offset_steps_max", 1),
        ("moving_recall", 2),
        ("moving_recall_out", 2),
        ("moving_recall_back", 2),
    ]
    rows = []
    for mode, per_type in summary.items():
        for m, per in per_type.items():
            for e in per:
                k = f"manipulation.summary.{mode}.{m}.{e}"
                rows.append(
                    [f"{m} mode {mode} {e}", *[page.cell(f"{k}.{c}", d) for c, d in columns]]
                )
    page.table(
        [
            "type / engine",
            "strokes followed",
            "out",
            "back",
            "median follow",
            "strokes scored",
            "saturated",
            "trials at the limit before the first stroke",
            "entry offset (steps)",
            "largest",
            "recall on moving frames",
            "out",
            "back",
        ],
        rows,
    )


def _sweep_section(page: Page, out: Path, sweep: Mapping[str, Any], engines: Sequence[str]) -> None:
    page.heading("Speed sweep: recall against mean stroke speed", anchor="sweep")
    targets = "; ".join(
        f">= {t['recall']:.2f} from {t['from']:g} to {t['to']:g} counts/s"
        + (f" on {t['frames']} frames" if "frames" in t else "")
        for t in sweep["targets"]
    )
    page.para(
        f"Sweep {sweep['preset']}: every type at mean stroke speeds "
        f"{', '.join(f'{v:g}' for v in sweep['speeds'])} counts/s and amplitudes "
        f"{', '.join(f'{a:g}' for a in sweep['amplitudes'])} counts, "
        f"{sweep['repetitions']} out-and-back strokes per recording, finger modes "
        f"{', '.join(sweep['modes'])}, subjects {', '.join(map(str, sweep['subjects']))}, "
        "both recognisers on the same frames through the master's per-frame path. Recall is "
        "taken on the frames the operator's ground truth says the joint moves (labelled "
        "with the manipulation, stroke out or back): recognised when the master's command "
        "follows its joint. Visible frames are those on which the glove already shows the "
        "stroke: its reading has left the stroke's first reading by 2 counts (a held joint "
        "toggles between two adjacent counts); no causal recogniser can see the frames "
        "before, and the share of visible frames is the glove's ceiling. "
        f"Target: {targets}, in each direction. "
        "At the glove's 0.6-1.6 deg per count, 20 counts/s is about 12-32 deg/s."
    )
    src = _sweep_figure(out / "sweep.png", sweep, engines)
    page.figure(src, "Recall on moving frames against mean stroke speed, per type")
    header = ["type / engine", *[f"{v:g} counts/s" for v in sweep["speeds"]]]
    rows = []
    for m in sweep["by_speed"]:
        for e in engines:
            keys = (
                ("recall", ", moving"),
                ("recall_worse_direction", ", moving, worse direction"),
                ("visible_recall", ", visible"),
                ("visible_worse_direction", ", visible, worse direction"),
                ("ceiling", ": the glove's ceiling"),
            )
            for key, label in keys:
                if key not in sweep["by_speed"][m][e]:
                    continue
                rows.append(
                    [
                        f"{m} {e}{label}",
                        *[
                            page.cell(f"sweep.by_speed.{m}.{e}.{key}.{i}", 2)
                            for i in range(len(sweep["speeds"]))
                        ],
                    ]
                )
    page.table(header, rows)
    page.table(
        ["engine", "cells scored", "below target", "worst type", "mode", "amplitude (counts)",
         "speed (counts/s)", "recall out", "recall back", "target"],
        [
            [
                e,
                page.cell(f"sweep.verdict.{e}.rows"),
                page.cell(f"sweep.verdict.{e}.below_target"),
                *(
                    [
                        page.cell(f"sweep.verdict.{e}.worst.{k}", d)
                        for k, d in (("type", 0), ("mode", 0), ("amplitude", 0), ("speed", 0),
                                     ("recall_out", 2), ("recall_back", 2), ("target", 2))
                    ]
                    if sweep["verdict"][e]["worst"] is not None
                    else []
                ),
            ]
            for e in engines
        ],
    )  # fmt: skip
    page.para(
        "Every (mode, type, amplitude, speed) cell, pooled over subjects, with follow per "
        "cell, is in results.json (sweep.rows)."
    )


def _sessions_section(page: Page, sessions: Mapping[str, Any], engines: Sequence[str]) -> None:
    page.heading("Mixed sessions: does every manipulation work?", anchor="sessions")
    page.para(
        "The session scenario per finger mode: whether the master reached every "
        "manipulation the session performs (in a manipulation state with that type), and "
        "recall pooled over the frames of static gestures and the frames on which the "
        "operator's ground truth says a manipulation's joint moves (recall), or only those "
        "of them the glove already shows (recall, visible; the speed sweep's visible "
        "frames). A moving frame counts when the master's command follows the joint."
    )
    modes = list(sessions["summary"][engines[0]])
    keys = [("sessions", 0), ("reaching_all", 0), ("recall", 3)]
    if "recall_visible" in sessions["summary"][engines[0]][modes[0]]:
        keys.append(("recall_visible", 3))
    names = {"sessions": "sessions", "reaching_all": "reaching all", "recall": "recall",
             "recall_visible": "recall, visible"}  # fmt: skip
    page.table(
        ["mode", *[f"{e} {names[k]}" for e in engines for k, _ in keys]],
        [
            [
                m,
                *[page.cell(f"sessions.summary.{e}.{m}.{k}", d) for e in engines for k, d in keys],
            ]
            for m in modes
        ],
    )
    missing = [
        (i, e)
        for i, s in enumerate(sessions["sessions"])
        for e in engines
        if not s[e]["reaches_all"]
    ]
    if missing:
        page.table(
            ["session", "mode", "subject", "trial", "engine", "manipulations never reached"],
            [
                [
                    f"{i + 1}",
                    page.cell(f"sessions.sessions.{i}.mode"),
                    page.cell(f"sessions.sessions.{i}.subject"),
                    page.cell(f"sessions.sessions.{i}.trial"),
                    f'<td class="text">{html.escape(e)}</td>',
                    f'<td class="text">'
                    f"{html.escape(', '.join(sessions['sessions'][i][e]['missing']))}</td>",
                ]
                for i, e in missing
            ],
        )


def _everyday_section(page: Page, everyday: Mapping[str, Any], engines: Sequence[str]) -> None:
    page.heading("Everyday movement: commands nobody intended", anchor="everyday")
    if "summary" not in everyday:
        page.para(f"Not run: {everyday.get('skipped', 'not asked for')}.")
        return
    page.para(
        f"Scenario {everyday['scenario']!r}, subjects "
        f"{', '.join(map(str, everyday['subjects']))} in turn. No manipulation is intended: "
        "a false onset is the master entering a manipulation state on a frame not labelled "
        "with it, or a DoF's command changing there (once per manipulation run and DoF). "
        "Longest unrecognised hold: the longest time one state other than standby was held "
        "while no gesture was recognised."
    )
    page.table(
        ["engine", "minutes", "false onsets", "per minute", "longest unrecognised hold (s)",
         "in state", "commands issued"],
        [
            [
                e,
                page.cell("everyday.minutes", 1),
                page.cell(f"everyday.summary.{e}.onsets"),
                page.cell(f"everyday.summary.{e}.per_minute", 2),
                page.cell(f"everyday.summary.{e}.longest_hold_s", 1),
                page.cell(f"everyday.summary.{e}.longest_hold_state"),
                page.cell(f"everyday.summary.{e}.commands"),
            ]
            for e in engines
        ],
    )  # fmt: skip


# -- the demo report ---------------------------------------------------------------------


def _demo_timeline(
    path: Path, run: DemoRun, slave_names: Sequence[str], names: Sequence[str]
) -> str:
    from .demo import STATE_ORDER

    tr = run.trace
    fig = new_figure(12.0, 9.0)
    axes = fig.subplots(3, 1, sharex=True, gridspec_kw={"height_ratios": [1.5, 1.4, 2.0]})
    plot_gestures(axes[0], tr.t, tr.gestures, names)
    axes[0].set_ylabel("recognised")
    axes[0].set_title(
        f"{run.config.engine} recogniser, {run.config.url}: gesture, states and task position "
        "per frame",
        fontsize="medium",
    )
    plot_states(axes[1], tr.t, {"master": tr.states, "slave": slave_names}, STATE_ORDER)
    axes[1].set_ylabel("state")
    plot_task(axes[2], tr.t, tr.sent)
    axes[2].set_xlabel("glove time (s)")
    return save_figure(fig, path)


def _demo_engines(path: Path, run: DemoRun) -> str:
    traces = run.offline
    fig = new_figure(12.0, 3.4 * len(traces))
    axes = fig.subplots(len(traces), 1, sharex=True, sharey=True, squeeze=False)
    for ax, (engine, tr) in zip(axes[:, 0], traces.items(), strict=True):
        plot_task(ax, tr.t, tr.sent, title=f"{_ENGINE_LABEL.get(engine, engine)}")
        for i in range(1, len(tr)):
            if tr.labels[i] != tr.labels[i - 1] and tr.labels[i] in DOF_NAMES:
                ax.axvline(tr.t[i], color="#bbb", lw=0.6, ls=":")
                ax.annotate(
                    str(tr.labels[i]),
                    (tr.t[i], 0.98),
                    xycoords=("data", "axes fraction"),
                    fontsize="x-small",
                    va="top",
                    ha="left",
                )
    axes[-1, 0].set_xlabel("glove time (s)")
    return save_figure(fig, path)


def write_demo_report(out: Path, run: DemoRun, results: dict[str, Any]) -> Path:
    """Write ``index.html``, the figures and ``results.json`` of ``handyman demo``.

    ``results`` is :func:`handyman.apps.demo.demo_results` plus ``provenance``. Returns the
    path of ``index.html``.
    """
    from .demo import slave_per_frame

    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "results.json", results)
    lib_names = results["recognition"][next(iter(results["recognition"]))]["classes"]
    cfg = results["config"]
    page = Page(
        "handyman demo: glove → master → one byte per frame over UDP → slave → hand", results
    )
    fit = cfg.get("fit", 1.0)
    page.para(
        f"The virtual operator (subject {cfg['subject']}, seed {cfg['seed']}, "
        f"{cfg['mode']}-finger mode"
        + (f", glove misfit {fit:g}" if fit != 1.0 else "")
        + f") performs the '{cfg['scenario']}' scenario; the master "
        f"recognises it with the {cfg['engine']} recogniser"
        + (f" and the user library {cfg['library']}" if cfg.get("library") else "")
        + " and sends "
        + (
            "one sealed datagram (authenticated mode) per glove frame"
            if cfg.get("auth")
            else "one byte per glove frame"
        )
        + " over UDP on 127.0.0.1 to a separate slave process driving the "
        + ("simulated MuJoCo hand" if cfg["robot"] == "sim" else "no robot (--robot none)")
        + f". Glove frames were played at {cfg['speed']:g}× real time. Every number on this "
        "page is in results.json.",
        cls="meta",
    )
    page.code(str(results["provenance"]["command"]))

    page.heading("Outcome", anchor="outcome")
    page.table(
        ["check", "value"],
        [
            ["master's final state", page.cell("consistency.master_final")],
            ["slave's final state", page.cell("consistency.slave_final")],
            ["slave in step with the master", page.cell("consistency.state_in_step")],
            [
                "slave's final task position equals the master's last sent",
                page.cell("consistency.task_matches"),
            ],
            [
                "offline replay of the frames equals the live master",
                page.cell("consistency.offline_matches_live"),
            ],
            ["glove frames", page.cell("glove.frames")],
            ["glove time (s)", page.cell("glove.seconds", 1)],
            ["datagrams sent", page.cell("link.sent")],
            ["datagrams received by the slave", page.cell("link.received")],
        ],
    )

    page.heading("Per frame: gesture, master and slave state, task position", anchor="timeline")
    slave_names = slave_per_frame(run)
    page.figure(
        _demo_timeline(out / "timeline.png", run, slave_names, lib_names),
        "Top: the gesture recognised on each frame. Middle: the master's state and the "
        "slave's (its state and mode on the same scale; the slave has release instead "
        "of formations). Bottom: the task position of every DoF as sent on the link.",
    )
    rows = [
        [f"{c['t']:.2f} s", page.cell(f"changes.{i}.master")]
        for i, c in enumerate(results["changes"])
    ]
    page.table(["glove time", "master state (and manipulation type) from then on"], rows)

    if results["snapshots"]:
        page.heading("The simulated hand at key moments", anchor="snapshots")
        cells = []
        for i, snap in enumerate(results["snapshots"]):
            label = str(lookup(results, f"snapshots.{i}.label"))
            when = snap["glove_t"]
            caption = (f"glove t ≈ {format_value(when, 1)} s: " if when is not None else "") + label
            cells.append(
                f'<figure><img src="{html.escape(snap["file"])}" alt="{html.escape(label)}">'
                f"<figcaption>{html.escape(caption)}</figcaption></figure>"
            )
        page.raw(f'<div class="snaps">{"".join(cells)}</div>')
        page.para(
            "Written by the slave process (handyman slave --robot sim --snapshots DIR) at the "
            "end of every task state, and when it stops. The glove time is that of the last "
            "frame the master had sent by then."
        )

    page.heading(
        "Each manipulation of the session, both recognisers on the same frames",
        anchor="manipulations",
    )
    page.figure(
        _demo_engines(out / "engines.png", run),
        "The same glove frames through the master with each recogniser (offline): "
        "task position of every DoF; dotted lines mark where the operator starts each "
        "manipulation.",
    )
    header = [
        "type / engine",
        "frames",
        "unintended travel (deg/mm)",
        "unintended recognised",
        "jitter (/s)",
        "dropouts (/s)",
        "recognised",
        "strokes",
        "ROM mean",
        "ROM peak",
    ]
    rows = []
    for m, per in results["manipulations"].items():
        for e in per:
            k = f"manipulations.{m}.{e}"
            rows.append(
                [
                    f"{m} {e}",
                    page.cell(f"{k}.frames"),
                    page.cell(f"{k}.unintended_travel", 1),
                    page.cell(f"{k}.unintended_recognition", 3),
                    page.cell(f"{k}.jitter", 2),
                    page.cell(f"{k}.dropouts", 2),
                    page.cell(f"{k}.recognised", 3),
                    page.cell(f"{k}.strokes"),
                    page.cell(f"{k}.rom_mean", 1),
                    page.cell(f"{k}.rom_peak", 1),
                ]
            )
    page.table(header, rows)
    page.para(
        "Unintended travel: commanded movement of the other DoFs while the operator performs "
        "this manipulation. Unintended recognised: share of its frames recognised as another "
        "manipulation. Jitter: reversals of the commanded displacement per second of steady "
        "motion. Dropouts: the intended gesture lost per second of steady motion. ROM: each "
        "stroke's peak command in the direction of motion (deg or mm). Definitions: "
        "handyman.apps.evaluation."
    )
    for i, item in enumerate(results["not_entered"]):
        states = ", ".join(lookup(results, f"not_entered.{i}.master_states"))
        page.para(
            f"The operator performed {item['manipulation']} on {item['frames']} frames, but the "
            f"live master never entered it: it was in {states} then, where the gestures "
            "leading to it are not admissible (docs/state-machines.md), so the rows above "
            "show nothing commanded."
        )
    page.heading("Recognition", anchor="recognition")
    engines = list(results["recognition"])
    rows = [
        [g, *[page.cell(f"recognition.{e}.recall.{g}", 3) for e in engines]]
        for g in results["recognition"][engines[0]]["classes"]
    ]
    rows.append(
        [
            "all frames counted (accuracy)",
            *[page.cell(f"recognition.{e}.accuracy", 3) for e in engines],
        ]
    )
    page.table(["gesture", *[f"{e} recall" for e in engines]], rows)
    page.para(
        "Labelled frames, closed loop (the recogniser sees the master's state); between "
        "postures nothing is counted, and a manipulation's frames count while its tested "
        "joints move."
    )

    if "missed" in results:
        _missed_section(page, results)

    page.heading("Link, latency and timing", anchor="link")
    page.table(
        ["item", "value"],
        [
            ["lost datagrams", page.cell("link.lost")],
            ["invalid datagrams", page.cell("link.invalid")],
            ["from unknown peers", page.cell("link.unknown_peer")],
            ["gaps > 1.5 frames at the slave", page.cell("link.gaps")],
            ["watchdog link losses (> 0.1 s without a byte)", page.cell("link.link_losses")],
            ["values ignored by the slave", page.cell("link.ignored")],
            [
                "payload bit/s (per second of glove time)",
                page.cell("link.bandwidth.payload_bps", 0),
            ],
            ["wire bit/s with IPv4 + UDP headers", page.cell("link.bandwidth.wire_bps", 0)],
            ["master per-frame latency p50 (µs)", page.cell("latency.p50_us", 1)],
            ["master per-frame latency p99 (µs)", page.cell("latency.p99_us", 1)],
            ["master per-frame latency max (µs)", page.cell("latency.max_us", 1)],
            ["master state change → slave in step, p50 (ms)", page.cell("link.lag.p50_ms", 1)],
            ["master state change → slave in step, max (ms)", page.cell("link.lag.max_ms", 1)],
            ["state changes followed", page.cell("link.lag.changes")],
            ["slave start-up (s)", page.cell("timings.slave_start_s", 2)],
            ["master run, wall clock (s)", page.cell("timings.master_s", 2)],
            ["start to slave stopped (s)", page.cell("timings.live_s", 2)],
            *(
                [
                    [f"authenticated mode: datagrams {k}", page.cell(f"link.auth.{k}")]
                    for k in results["link"]["auth"]
                ]
                if results["link"].get("auth")
                else []
            ),
        ],
    )
    page.para(
        "Latency: a glove frame entering the master's per-frame path (features, recogniser, "
        "state machine, displacement, schedule) until its byte has left the UDP socket. "
        "State change → slave in step: from the master's first state word of a change to the "
        "slave's log event, by wall clock; the slave acts on the second copy, one frame "
        "later, i.e. 1/(90·speed) s. A gap or watchdog loss is the slave's loop pausing "
        "(the simulation or a snapshot taking longer than a frame), not the network."
    )
    page.heading("Files", anchor="files")
    page.raw(
        '<ul><li><a href="results.json">results.json</a>: every number above</li>'
        '<li><a href="master.jsonl">master.jsonl</a>, <a href="slave.jsonl">slave.jsonl</a>: '
        "the two processes' logs (docs/protocol.md, Logs)</li></ul>"
    )
    _provenance_table(page)
    index = out / "index.html"
    index.write_text(page.render(), encoding="utf-8")
    return index


def _missed_section(page: Page, results: Mapping[str, Any]) -> None:
    """Frames a gesture was expected on but not recognised, with the coach's advice for
    one frame of each of the longest spans (``results["missed"]``,
    :func:`handyman.apps.demo.missed_frames`)."""
    missed = results["missed"]
    page.heading("Missed frames: what the hand did wrong", anchor="missed")
    page.table(
        ["frames", "count"],
        [
            ["counted for recognition", page.cell("missed.counted")],
            ["expected gesture not recognised", page.cell("missed.missed")],
            ["spans of consecutive missed frames", page.cell("missed.spans")],
            *[[g, page.cell(f"missed.by_gesture.{g}")] for g in missed["by_gesture"]],
        ],
    )
    if not missed["shown"]:
        page.para("The fuzzy recogniser recognised every counted frame as its gesture.")
        return
    rows = []
    for i in range(len(missed["shown"])):
        k = f"missed.shown.{i}"
        rows.append(
            [
                f"span {i + 1}",
                page.cell(f"{k}.expected"),
                page.cell(f"{k}.start_t", 2),
                page.cell(f"{k}.frames"),
                page.cell(f"{k}.state"),
                page.cell(f"{k}.recognised"),
                page.cell(f"{k}.strength", 2),
                page.cell(f"{k}.posture", 2),
                page.cell(f"{k}.firing"),
                page.cell(f"{k}.worst"),
                page.cell(f"{k}.hint"),
            ]
        )
    page.table(
        [
            "span",
            "expected",
            "from (s)",
            "frames",
            "master state",
            "recognised",
            "closeness",
            "posture",
            "also firing",
            "most in the way",
            "what to change (middle frame)",
        ],
        rows,
    )
    page.para(
        "The fuzzy recogniser on the same frames (offline). Counted frames as in the "
        "recognition table; for each of the longest spans of consecutive missed frames, "
        "the gesture coach's advice for its middle frame in the state the recogniser saw: "
        "closeness is the expected gesture's firing strength, posture the same without "
        "its rate terms, and each input outside its label's range with the move that "
        "brings it in (handyman coach gives the same advice live; docs/coach.md). The "
        "full advice is in results.json."
    )


def markdown_summary(results: Mapping[str, Any]) -> str:
    """The eval's main tables as Markdown (``summary.md`` in the report folder, and what
    ``docs/results.md`` shows), numbers formatted as on the page."""
    f = format_value
    cfg = results["config"]
    lines = [
        f"Measured with `{results['provenance']['command']}` "
        f"({results['provenance']['created']}, {results['elapsed_s']:.0f} s) on the "
        f"{_subject_phrase(cfg)}.",
        "",
    ]
    if cfg.get("subject_note"):
        lines += [f"**Note:** {cfg['subject_note']}.", ""]
    if results.get("targets"):
        lines += ["| # | target | measured here | verdict |", "|---|---|---|---|"]
        for i, t in enumerate(results["targets"], start=1):
            lines.append(f"| {i} | {t['target']} | {t['measured']} | {t['verdict']} |")
        lines.append("")
    lines += ["| # | thesis | measured here | verdict |", "|---|---|---|---|"]
    for i, c in enumerate(results["claims"], start=1):
        lines.append(f"| {i} | {c['thesis']} | {c['measured']} | {c['verdict']} |")
    summary = results["manipulation"]["summary"]
    cols = [
        ("trials_with_drift", 0),
        ("trials_with_performing_drift", 0),
        ("drift_total_sum", 1),
        ("drift_peak_max", 1),
        ("unintended_recognition", 4),
        ("jitter", 2),
        ("flicker_onset", 2),
        ("flicker_later", 2),
        ("onset_offset", 1),
        ("reach", 2),
        ("follow", 2),
        ("stroke_sd", 2),
    ]
    head = [
        "mode",
        "type",
        "engine",
        "trials",
        "drift trials",
        "while performing",
        "travel",
        "peak",
        "other type recognised",
        "jitter /s",
        "dropouts /s first stroke",
        "later",
        "entry offset",
        "reach",
        "follow",
        "stroke SD",
    ]
    lines += ["", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for mode, per_type in summary.items():
        for m, per in per_type.items():
            for e, cell in per.items():
                vals = [f(cell[k], d) for k, d in cols]
                lines.append(
                    f"| {mode} | {m} | {e} | {cell['trials']} | " + " | ".join(vals) + " |"
                )
    lines += _markdown_truth(results)
    rec = results.get("recognition")
    if rec:
        lines += ["", "| engine | frames counted | accuracy |", "|---|---|---|"]
        for e, r in rec["engines"].items():
            lines.append(f"| {e} | {r['frames']} | {f(r['accuracy'], 3)} |")
    link = results["link"]
    lines += ["", "| stream | payload bit/s | wire bit/s |", "|---|---|---|"]
    for label, k in (
        ("one byte per frame", "one_byte"),
        ("22 raw sensors", "raw_sensors_8bit"),
        ("22 float32 angles", "float32_angles"),
    ):
        lines.append(f"| {label} | {f(link[k]['payload_bps'], 0)} | {f(link[k]['wire_bps'], 0)} |")
    lines += ["", "| engine | latency p50 (µs) | p99 (µs) | max (µs) |", "|---|---|---|---|"]
    for e, lat in results["latency"].items():
        lines.append(
            f"| {e} | {f(lat['p50_us'], 1)} | {f(lat['p99_us'], 1)} | {f(lat['max_us'], 1)} |"
        )
    for item in results["ninapro"]:
        lines.append("")
        lines.append(
            f"NinaPro `{Path(item['file']).name}` ({f(item['seconds'], 1)} s): "
            + "; ".join(
                f"{e}: {item[e]['total']} commands ({f(item[e]['per_minute']['total'], 2)}/min)"
                + (
                    f", {item[e]['onsets']['onsets']} false manipulation onsets "
                    f"({f(item[e]['onsets']['per_minute'], 2)}/min), longest unrecognised "
                    f"hold {f(item[e]['longest_hold']['seconds'], 1)} s"
                    if "onsets" in item[e]
                    else ""
                )
                for e in results["config"]["engines"]
            )
        )
    return "\n".join(lines) + "\n"


def _markdown_truth(results: Mapping[str, Any]) -> list[str]:
    """The sweep, following/entry, mixed-session and everyday tables as Markdown."""
    f = format_value
    engines = list(results["config"]["engines"])
    lines: list[str] = []
    sweep = results.get("sweep")
    if sweep:
        speeds = sweep["speeds"]
        lines += [
            "",
            f"Speed sweep ({sweep['preset']}; amplitudes "
            f"{', '.join(f'{a:g}' for a in sweep['amplitudes'])} counts; modes "
            f"{', '.join(sweep['modes'])}): recall on moving frames (worse direction in "
            "brackets) / on visible frames (worse direction) / the glove's ceiling, by mean "
            "stroke speed, counts/s.",
            "",
            "| type | engine | " + " | ".join(f"{v:g}" for v in speeds) + " |",
            "|---|---|" + "---|" * len(speeds),
        ]
        for m, per in sweep["by_speed"].items():
            for e in engines:
                c = per[e]
                vals = [
                    f"{f(r, 2)} ({f(w, 2)})"
                    for r, w in zip(c["recall"], c["recall_worse_direction"], strict=True)
                ]
                if "visible_recall" in c:
                    vals = [
                        f"{v} / {f(r, 2)} ({f(w, 2)}) / {f(k, 2)}"
                        for v, r, w, k in zip(
                            vals, c["visible_recall"], c["visible_worse_direction"],
                            c["ceiling"], strict=True,
                        )
                    ]  # fmt: skip
                lines.append(f"| {m} | {e} | " + " | ".join(vals) + " |")
    summary = results["manipulation"]["summary"]
    first = next(iter(next(iter(summary.values())).values()))
    if "follow_fraction" in first[engines[0]]:
        cols = [
            ("follow_fraction", 2),
            ("follow_fraction_out", 2),
            ("follow_fraction_back", 2),
            ("follow_median", 2),
            ("strokes_saturated", 0),
            ("trials_saturated_before_first", 0),
            ("entry_offset_steps_max", 1),
            ("moving_recall_out", 2),
            ("moving_recall_back", 2),
        ]
        lines += [
            "",
            "| mode | type | engine | strokes followed | out | back | median follow | "
            "saturated strokes | trials at the limit before the first stroke | "
            "entry offset (steps, largest) | recall on moving frames, out | back |",
            "|" + "---|" * 12,
        ]
        for mode, per_type in summary.items():
            for m, per in per_type.items():
                for e, cell in per.items():
                    vals = [f(cell[k], d) for k, d in cols]
                    lines.append(f"| {mode} | {m} | {e} | " + " | ".join(vals) + " |")
    sessions = results.get("sessions")
    if sessions:
        lines += [
            "",
            "| mode | engine | sessions | reaching every manipulation | pooled recall | "
            "pooled recall, visible frames |",
            "|---|---|---|---|---|---|",
        ]
        for e in engines:
            for mode, x in sessions["summary"][e].items():
                lines.append(
                    f"| {mode} | {e} | {x['sessions']} | {x['reaching_all']} | "
                    f"{f(x['recall'], 3)} | {f(x.get('recall_visible'), 3)} |"
                )
    everyday = results.get("everyday") or {}
    if "summary" in everyday:
        lines += [
            "",
            f"Everyday movement (`{everyday['scenario']}`, {f(everyday['minutes'], 1)} min):",
            "",
            "| engine | false onsets | per minute | longest unrecognised hold (s) |",
            "|---|---|---|---|",
        ]
        for e in engines:
            x = everyday["summary"][e]
            lines.append(
                f"| {e} | {x['onsets']} | {f(x['per_minute'], 2)} | {f(x['longest_hold_s'], 1)} |"
            )
    elif everyday:
        lines += ["", f"Everyday movement: not run ({everyday['skipped']})."]
    return lines
