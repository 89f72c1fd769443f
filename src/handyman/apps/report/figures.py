"""The report figures: matplotlib helpers (an Agg figure, PNG saving, task / gesture /
state plots) and the eval and demo figures built from them.

matplotlib (extra ``plots``) is imported only when a figure is drawn (:func:`new_figure`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ...core.vocabulary import DOFS
from ...errors import HandymanError

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from numpy.typing import NDArray

    from ..demo import DemoRun
    from ..experiments import Trace

__all__ = [
    "DOF_COLORS",
    "ROTATIONS",
    "TRANSLATIONS",
    "new_figure",
    "plot_gestures",
    "plot_states",
    "plot_task",
    "plot_task_split",
    "save_figure",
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


#: The DoFs in degrees and those in millimetres: never on one y-axis.
ROTATIONS: tuple[str, ...] = ("XR", "YR", "ZR")
TRANSLATIONS: tuple[str, ...] = ("XT", "YT", "ZT", "PG")


def plot_task(
    ax: Axes,
    t: NDArray[np.float64],
    task: NDArray[np.float64],
    *,
    intended: str | None = None,
    title: str | None = None,
    dofs: Sequence[str] = ROTATIONS,
    legend: bool = True,
) -> None:
    """The task position of ``dofs`` (all in one unit: :data:`ROTATIONS` in deg or
    :data:`TRANSLATIONS` in mm) over time on one axis, the intended DoF bold; ``task`` is
    ``(n, 7)`` in :data:`DOFS` order. The legend goes to the right of the axis."""
    units = {"deg" if d in ROTATIONS else "mm" for d in dofs}
    if len(units) != 1:
        raise ValueError(f"degrees and millimetres on one axis: {list(dofs)}")
    for d in dofs:
        bold = d == intended
        ax.plot(
            t,
            task[:, DOFS.index(d)],
            color=DOF_COLORS[d],
            lw=2.4 if bold else 1.1,
            zorder=3 if bold else 2,
            label=f"{d} (intended)" if bold else d,
        )
    ax.axhline(0.0, color="#999", lw=0.6, zorder=1)
    unit = units.pop()
    ax.set_ylabel(f"{'rotation' if unit == 'deg' else 'translation'} ({unit})")
    ax.grid(alpha=0.3)
    if legend:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small", frameon=False)
    if title:
        ax.set_title(title, fontsize="medium", loc="left")


def plot_task_split(
    ax_deg: Axes,
    ax_mm: Axes,
    t: NDArray[np.float64],
    task: NDArray[np.float64],
    *,
    intended: str | None = None,
    legend: bool = True,
) -> None:
    """:func:`plot_task` twice: the rotations (deg) on ``ax_deg``, the translations and
    the trigger (mm) on ``ax_mm``."""
    plot_task(ax_deg, t, task, intended=intended, dofs=ROTATIONS, legend=legend)
    plot_task(ax_mm, t, task, intended=intended, dofs=TRANSLATIONS, legend=legend)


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


# -- the eval figures ------------------------------------------------------------------


def _thesis_figure(
    path: Path, manipulation: str, traces: Mapping[str, Trace], names: Sequence[str]
) -> str:
    """Per engine (a column): the rotations (deg), the translations (mm) and the
    recognised gesture over time, the intended DoF bold."""
    engines = list(traces)
    fig = new_figure(6.2 * len(engines), 7.0)
    axes = fig.subplots(
        3, len(engines), squeeze=False, sharex="col", gridspec_kw={"height_ratios": [1.6, 1.6, 1]}
    )
    for row, dofs in ((0, ROTATIONS), (1, TRANSLATIONS)):
        cols = [DOFS.index(d) for d in dofs]
        # A panel where nothing moves still spans ±1 deg or mm, so a flat line reads as 0.
        lo = min(-1.0, *(float(tr.sent[:, cols].min()) for tr in traces.values()))
        hi = max(1.0, *(float(tr.sent[:, cols].max()) for tr in traces.values()))
        pad = 0.08 * max(hi - lo, 1.0)
        for j, engine in enumerate(engines):
            tr = traces[engine]
            plot_task(
                axes[row, j],
                tr.t,
                tr.sent,
                intended=manipulation,
                dofs=dofs,
                title=(
                    f"{manipulation} using {_ENGINE_LABEL.get(engine, engine)}: the bold line "
                    "should move, the others stay flat"
                    if row == 0
                    else None
                ),
                legend=j == len(engines) - 1,
            )
            axes[row, j].set_ylim(lo - pad, hi + pad)
    for j, engine in enumerate(engines):
        tr = traces[engine]
        plot_gestures(axes[2, j], tr.t, tr.gestures, names)
        axes[2, j].set_xlabel("glove time (s)")
        axes[2, j].set_ylabel("recognised")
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
    """One bar per (type, engine) of ``summary[mode][type][engine][key]``, a unitless
    value (a share or a ratio), so every type shares the axis; the axis starts at 0."""
    cells = summary[mode]
    types = list(cells)
    fig = new_figure(7.5, 3.2)
    ax = fig.add_subplot()
    width = 0.8 / max(len(engines), 1)
    top = 0.0
    for j, e in enumerate(engines):
        vals = [cells[m][e][key] or 0.0 for m in types]
        top = max(top, *vals)
        ax.bar(
            np.arange(len(types)) + (j - (len(engines) - 1) / 2) * width,
            vals,
            width,
            label=_ENGINE_LABEL.get(e, e),
            color=("#1f4e79", "#e07b00")[j % 2],
        )
    ax.set_xticks(range(len(types)), types)
    ax.set_ylim(0.0, max(0.05, 1.15 * top))
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize="medium")
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize="small")
    return save_figure(fig, path)


def per_subject(
    trials: Sequence[Mapping[str, Any]], metric: Sequence[str]
) -> dict[str, dict[str, dict[int, float]]]:
    """``engine → type → subject → mean`` of one trial metric (a key path into each
    trial's ``metrics``, e.g. ``("moving_recall", "recall")``) over that subject's trials
    and finger modes; trials without the value are left out."""
    sums: dict[tuple[str, str, int], list[float]] = {}
    for t in trials:
        node: Any = t["metrics"]
        for k in metric:
            node = node.get(k) if isinstance(node, Mapping) else None
        if isinstance(node, int | float) and not isinstance(node, bool):
            sums.setdefault((t["engine"], t["manipulation"], int(t["subject"])), []).append(
                float(node)
            )
    out: dict[str, dict[str, dict[int, float]]] = {}
    for (e, m, subj), vals in sums.items():
        out.setdefault(e, {}).setdefault(m, {})[subj] = float(np.mean(vals))
    return out


def _subject_figure(path: Path, trials: Sequence[Mapping[str, Any]], engines: Sequence[str]) -> str:
    """Per subject, per type: recall on the frames where the joint moves and the share
    of strokes the command followed (one row each, one column per engine)."""
    metrics = (
        (("moving_recall", "recall"), "recall on moving frames"),
        (("follow", "fraction"), "strokes followed (share)"),
    )
    data = [per_subject(trials, key) for key, _ in metrics]
    types = [m for m in DOFS if any(m in d.get(e, {}) for d in data for e in engines)]
    subjects = sorted({s for d in data for e in d.values() for v in e.values() for s in v})
    fig = new_figure(4.8 * len(engines) + 1.6, 5.4)
    axes = fig.subplots(len(metrics), len(engines), squeeze=False, sharey="row", sharex=True)
    marks = "os^Dv<>ph*"
    for r, ((_, label), d) in enumerate(zip(metrics, data, strict=True)):
        for c, e in enumerate(engines):
            ax = axes[r, c]
            for k, subj in enumerate(subjects):
                xs = [i + (k - (len(subjects) - 1) / 2) * 0.12 for i, m in enumerate(types)
                      if subj in d.get(e, {}).get(m, {})]  # fmt: skip
                ys = [d[e][m][subj] for m in types if subj in d.get(e, {}).get(m, {})]
                ax.plot(xs, ys, marks[k % len(marks)], ms=5, label=f"subject {subj}")
            ax.set_xticks(range(len(types)), types)
            ax.set_ylim(-0.02, 1.05)
            ax.grid(alpha=0.3)
            if r == 0:
                ax.set_title(_ENGINE_LABEL.get(e, e), fontsize="medium")
            if c == 0:
                ax.set_ylabel(label)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=min(len(labels), 8),
               fontsize="small", frameon=False)  # fmt: skip
    fig.suptitle(
        "Per subject (each marker one subject, mean over its trials and finger modes):\n"
        "markers far apart mean a type works for some operators and not others",
        fontsize="medium",
    )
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
            ax.hlines(r, lo, hi, color="#cf222e", lw=1.2, ls="-.")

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
        "glove already shows (dashed), by mean stroke speed:\na point in the red area, "
        "below the red target line, misses the target",
        fontsize="medium",
    )
    return save_figure(fig, path)


# -- the demo figures ------------------------------------------------------------------


def _demo_timeline(
    path: Path, run: DemoRun, slave_names: Sequence[str], names: Sequence[str]
) -> str:
    from ..demo import STATE_ORDER

    tr = run.trace
    fig = new_figure(12.0, 10.5)
    axes = fig.subplots(4, 1, sharex=True, gridspec_kw={"height_ratios": [1.5, 1.4, 1.2, 1.2]})
    plot_gestures(axes[0], tr.t, tr.gestures, names)
    axes[0].set_ylabel("recognised gesture")
    axes[0].set_title(
        f"The live run ({run.config.engine} recogniser): what was recognised, the master's "
        "and slave's state, and the task position the master sent, per glove frame",
        fontsize="medium",
    )
    plot_states(axes[1], tr.t, {"master": tr.states, "slave": slave_names}, STATE_ORDER)
    axes[1].set_ylabel("state")
    plot_task_split(axes[2], axes[3], tr.t, tr.sent)
    axes[3].set_xlabel("glove time (s)")
    return save_figure(fig, path)


def _demo_engines(path: Path, run: DemoRun) -> str:
    traces = run.offline
    fig = new_figure(12.0, 4.4 * len(traces))
    axes = fig.subplots(2 * len(traces), 1, sharex=True, squeeze=False)
    for k, (engine, tr) in enumerate(traces.items()):
        ax_deg, ax_mm = axes[2 * k, 0], axes[2 * k + 1, 0]
        plot_task_split(ax_deg, ax_mm, tr.t, tr.sent)
        ax_deg.set_title(
            f"{_ENGINE_LABEL.get(engine, engine)}: task position sent (each DoF should move "
            "only during its own manipulation, marked by the dotted lines)",
            fontsize="medium",
            loc="left",
        )
        for ax in (ax_deg, ax_mm):
            for i in range(1, len(tr)):
                if tr.labels[i] != tr.labels[i - 1] and tr.labels[i] in DOFS:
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
