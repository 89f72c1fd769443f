"""Figures of the object's motion (matplotlib, through :func:`.figures.new_figure`): the
object's measured pose against the commanded task position per DoF, and the latency from
a stroke to the object's first motion by stage.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ...core.vocabulary import DOFS
from .figures import DOF_COLORS, new_figure, save_figure

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = ["STAGE_COLORS", "STAGE_LABELS", "plot_latency_stages", "plot_pose_vs_command"]

#: What each latency stage is, for legends.
STAGE_LABELS: Mapping[str, str] = {
    "recogniser": "recogniser (rate filter, dwell)",
    "guard": "master guard (clutch)",
    "displacement": "displacement (dead band, quantum)",
    "schedule": "link schedule (slot for three copies)",
    "link": "link and slave (run of three)",
    "controller": "controller and physics",
    "sim_lag": "simulation falling behind (< 0: catching up)",
}
_MIN_HALF_SPAN = 1.0  # deg or mm: the least half height of a DoF's axis

#: One colour per stage.
STAGE_COLORS: Mapping[str, str] = {
    "recogniser": "#4c72b0",
    "guard": "#dd8452",
    "displacement": "#55a868",
    "schedule": "#da8bc3",
    "link": "#c44e52",
    "controller": "#8172b3",
    "sim_lag": "#937860",
}


def plot_pose_vs_command(
    path: Path,
    t: NDArray[np.float64],
    commanded: NDArray[np.float64],
    pose_t: NDArray[np.float64],
    pose: NDArray[np.float64],
    *,
    manipulation: Sequence[str | None] | None = None,
) -> str:
    """One axis per DoF (deg for rotations, mm for translations and the trigger): the task
    position the master sent and the held object's measured displacement from its grasp
    pose, on one time axis; returns the file name.

    Args:
        path: the PNG.
        t: (n,) frame times (s) of ``commanded``.
        commanded: (n, 7) the task position as sent (columns :data:`DOFS`).
        pose_t: (m,) times (s) of ``pose``, on the same time base.
        pose: (m, 7) the measured displacement (NaN while nothing is held).
        manipulation: (n,) the master's manipulation type per frame, to shade where each
            DoF was the commanded one.
    """
    fig = new_figure(12.0, 11.0)
    axes = fig.subplots(len(DOFS), 1, sharex=True)
    fig.suptitle(
        "Object pose against the commanded task position, per DoF\n"
        "the measured line should sit on the commanded one (a lag is the latency); "
        "the object moving where the commanded line is flat is unintended motion",
        fontsize="medium",
    )
    for k, (ax, dof) in enumerate(zip(axes, DOFS, strict=True)):
        unit = "deg" if dof.endswith("R") else "mm"
        if manipulation is not None:
            on = np.array([m == dof for m in manipulation])
            if on.any():
                ax.fill_between(
                    t, 0, 1, where=on, transform=ax.get_xaxis_transform(), color="#eee", lw=0
                )
        ax.step(t, commanded[:, k], where="post", color="#333", lw=1.0, label="commanded (sent)")
        ax.plot(pose_t, pose[:, k], color=DOF_COLORS[dof], lw=1.2, label="object, measured")
        ax.set_ylabel(f"{dof} ({unit})" if dof != "PG" else "PG trigger (mm)")
        lo, hi = ax.get_ylim()
        if hi - lo < 2 * _MIN_HALF_SPAN:  # hundredths of a grasp's give read as flat
            mid = (lo + hi) / 2
            ax.set_ylim(mid - _MIN_HALF_SPAN, mid + _MIN_HALF_SPAN)
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="upper left", fontsize="small", ncols=2)
    axes[-1].set_xlabel("glove time (s); shaded: the master commands this DoF")
    return save_figure(fig, path)


def plot_latency_stages(
    path: Path, by_type: Mapping[str, Any], *, goal_ms: float, stages: Sequence[str]
) -> str:
    """Per manipulation type, the median of each latency stage as stacked bars, with the
    end-to-end p50 and p95 marked and the goal drawn; returns the file name.

    Args:
        path: the PNG.
        by_type: :func:`handyman.apps.evaluation.object_motion.latency_summary`'s result.
        goal_ms: the p95 goal (ms).
        stages: stage names in order.
    """
    types = [d for d in (*DOFS, "all") if d in by_type and by_type[d]["moved"]]
    fig = new_figure(10.0, 2.2 + 0.5 * max(len(types), 1))
    ax = fig.subplots()
    ax.set_title(
        "Stroke onset in the glove stream → first object motion, per manipulation type\n"
        f"bars: the stages' medians; ◆ p50 and ▲ p95 of the total; the goal is p95 ≤ "
        f"{goal_ms:g} ms",
        fontsize="medium",
    )
    for y, dof in enumerate(types):
        left = 0.0
        for st in stages:
            v = by_type[dof]["stages_p50_ms"].get(st)
            if v is None:
                continue
            width = max(float(v), 0.0)
            ax.barh(y, width, left=left, color=STAGE_COLORS.get(st, "#999"),
                    label=STAGE_LABELS.get(st, st) if y == 0 else None)  # fmt: skip
            left += width
        total = by_type[dof]["total_ms"]
        ax.plot(total["p50"], y, "D", color="black", ms=5, label="total p50" if y == 0 else None)
        ax.plot(total["p95"], y, "^", color="black", ms=6, label="total p95" if y == 0 else None)
    ax.axvline(goal_ms, color="#c00", ls="--", lw=1.0, label=f"goal p95 {goal_ms:g} ms")
    ax.set_yticks(range(len(types)), [f"{d} ({by_type[d]['moved']})" for d in types])
    ax.invert_yaxis()
    ax.set_xlabel("ms (glove side on glove time, slave side at its real length)")
    ax.set_ylabel("type (strokes)")
    ax.grid(True, axis="x", alpha=0.3)
    fig.legend(loc="outside lower center", fontsize="x-small", ncols=5)  # clear of the bars
    return save_figure(fig, path)
