"""The pictures that explain the system rather than a run: the master's state diagram
drawn from its literal table (:data:`handyman.core.master.machine.TRANSITIONS`, never a
copy) and each gesture's prototype posture as five finger chains.

matplotlib is imported when a picture is drawn (:func:`.figures.new_figure`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ...core.master.machine import TRANSITIONS, MasterState
from .figures import DOF_COLORS, new_figure, save_figure

if TYPE_CHECKING:
    from ...core.gestures import GestureLibrary

__all__ = [
    "StateEdge",
    "draw_gesture_postures",
    "draw_state_diagram",
    "posture_angles",
    "state_edges",
]


@dataclass(frozen=True)
class StateEdge:
    """An arrow of the state diagram: the gestures that take ``source`` to ``target``."""

    source: str
    target: str
    gestures: tuple[str, ...]

    @property
    def label(self) -> str:
        """What the arrow is labelled with: nothing when its one gesture is the target's
        own name (``formation3`` → state ``formation3``), else the gestures."""
        if self.gestures == (self.target,):
            return ""
        return " ".join(self.gestures)


def state_edges(
    transitions: Mapping[tuple[MasterState, str], MasterState] = TRANSITIONS,
) -> list[StateEdge]:
    """One edge per (state, next state) pair of ``transitions`` that changes the state,
    with every gesture that takes it (in table order); gestures that keep the state
    (a manipulation gesture switching the type, the grasp gesture's pause) are left out."""
    edges: dict[tuple[str, str], list[str]] = {}
    for (state, gesture), target in transitions.items():
        if target is not state:
            edges.setdefault((state.value, target.value), []).append(gesture)
    return [StateEdge(s, t, tuple(g)) for (s, t), g in edges.items()]


#: Where each state sits in the diagram: columns standby → formation → grasp →
#: manipulation, one row per finger mode.
_ROW = {"2": 3.0, "3": 2.0, "5": 1.0, "_pistol": 0.0}
_COLUMN = {"formation": 1.0, "grasp": 2.0, "manipulation": 3.0}


def _position(state: str) -> tuple[float, float]:
    if state == "standby":
        return 0.0, 1.5
    for kind, x in _COLUMN.items():
        if state.startswith(kind):
            return x * 1.5, _ROW[state[len(kind) :]]
    raise ValueError(f"no place for state {state!r}")


def draw_state_diagram(path: Path) -> str:
    """The master's states and every arrow of :func:`state_edges`; returns the file name."""
    fig = new_figure(10.5, 4.6)
    ax = fig.add_subplot()
    states = [s.value for s in MasterState]
    for s in states:
        x, y = _position(s)
        kind = MasterState(s).kind
        face = {"standby": "#e8e8e8", "formation": "#fff2cc", "grasp": "#dae8fc"}.get(
            kind, "#d5e8d4"
        )
        ax.text(
            x,
            y,
            s,
            ha="center",
            va="center",
            fontsize=9,
            zorder=3,
            bbox={"boxstyle": "round,pad=0.35", "fc": face, "ec": "#555"},
        )
    from matplotlib.patches import FancyArrowPatch

    pairs = {(e.source, e.target) for e in state_edges()}
    for e in state_edges():
        (x0, y0), (x1, y1) = _position(e.source), _position(e.target)
        back = (e.target, e.source) in pairs
        over = e.source.startswith("manipulation") and e.target.startswith("formation")
        rad = 0.25 if back else (0.3 if over else (0.12 if e.target == "standby" else 0.0))
        arrow = FancyArrowPatch(
            (x0, y0),
            (x1, y1),
            connectionstyle=f"arc3,rad={rad}",
            arrowstyle="-|>",
            mutation_scale=11,
            shrinkA=30,
            shrinkB=30,
            color="#1f4e79" if e.label else ("#aaa" if e.target == "standby" else "#666"),
            lw=1.3 if e.label else (0.7 if e.target == "standby" else 1.0),
            zorder=2,
        )
        ax.add_patch(arrow)
        if e.label:
            ax.text(
                (x0 + x1) / 2,
                (y0 + y1) / 2 + 0.18,
                e.label,
                ha="center",
                va="bottom",
                fontsize=7.5,
                color="#1f4e79",
                zorder=4,
                bbox={"boxstyle": "square,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.8},
            )
    ax.set_xlim(-0.8, 5.3)
    ax.set_ylim(-0.5, 3.5)
    ax.axis("off")
    ax.set_title(
        "The master's task states: a grey arrow is taken on the gesture of the state it "
        "points to, a blue one on the gestures written on it\n(light grey: back to "
        "standby, which also releases what is held)",
        fontsize="medium",
    )
    return save_figure(fig, path)


# -- gesture postures ----------------------------------------------------------------

#: The glove's ten angle joints per finger: (base, proximal).
_FINGERS: tuple[tuple[str, str, str], ...] = (
    ("thumb", "TBase", "TProx"),
    ("index", "IBase", "IProx"),
    ("middle", "MBase", "MProx"),
    ("ring", "RBase", "RProx"),
    ("pinky", "PBase", "PProx"),
)


def posture_angles(library: GestureLibrary, name: str) -> dict[str, float]:
    """Approximate flexion (deg) of each angle joint in gesture ``name``'s prototype
    posture: its raw count placed between the joint's ``5``/``45``/``90`` labels' peaks
    (linear, clipped to 0..100 deg)."""
    proto = library.prototype(name)
    out: dict[str, float] = {}
    for var in library.inputs:
        if var.name not in proto:
            continue
        peaks = sorted(
            (
                float(np.mean(mf.params[1:-1])) if mf.type == "trapmf" else float(mf.params[1]),
                float(mf.name),
            )
            for mf in var.mfs
            if mf.name.isdigit()
        )
        counts, degs = zip(*peaks, strict=True)
        slope = (degs[-1] - degs[0]) / max(counts[-1] - counts[0], 1e-9)
        c = proto[var.name]
        if c < counts[0]:
            deg = degs[0] + (c - counts[0]) * slope
        elif c > counts[-1]:
            deg = degs[-1] + (c - counts[-1]) * slope
        else:
            deg = float(np.interp(c, counts, degs))
        out[var.name] = float(np.clip(deg, 0.0, 100.0))
    return out


def _chain(x0: float, y0: float, lengths: Sequence[float], angles: Sequence[float]) -> np.ndarray:
    """Points ``(len + 1, 2)`` of a planar finger chain from ``(x0, y0)`` pointing up,
    each joint flexing by its angle (deg) to the right."""
    pts = [(x0, y0)]
    total = 0.0
    for length, a in zip(lengths, angles, strict=True):
        total += np.radians(a)
        x, y = pts[-1]
        pts.append((x + length * np.sin(total), y + length * np.cos(total)))
    return np.array(pts)


def draw_gesture_postures(path: Path, library: GestureLibrary, columns: int = 7) -> str:
    """Every gesture's prototype posture: the five fingers side by side, seen from the
    side, each bending by its joints' flexion (:func:`posture_angles`; the outer joint
    follows the proximal at two thirds). Returns the file name."""
    names = list(library.names)
    rows = -(-len(names) // columns)
    fig = new_figure(1.6 * columns, 1.25 * rows)
    axes = fig.subplots(rows, columns, squeeze=False)
    for k, name in enumerate(names):
        ax = axes[k // columns, k % columns]
        ang = posture_angles(library, name)
        color = DOF_COLORS.get(name, "#333")
        for f, (finger, base, prox) in enumerate(_FINGERS):
            thumb = finger == "thumb"
            lengths = (0.45, 0.35) if thumb else (0.5, 0.33, 0.22)
            a = (ang[base], ang[prox]) if thumb else (ang[base], ang[prox], ang[prox] * 2 / 3)
            pts = _chain(f * 1.05, -0.3 if thumb else 0.0, lengths, a)
            ax.plot(pts[:, 0], pts[:, 1], "-o", color=color, lw=2.2, ms=2.5)
            ax.text(
                f * 1.05,
                -0.42 if thumb else -0.12,
                finger[0].upper(),
                ha="center",
                va="top",
                fontsize=6.5,
                color="#666",
            )
        ax.axhline(0.0, xmin=0.2, xmax=0.95, color="#bbb", lw=0.8)
        ax.set_xlim(-0.3, 5.3)
        ax.set_ylim(-0.55, 1.0)
        ax.set_aspect("equal")
        ax.axis("off")
        ax.set_title(name, fontsize=9)
    for k in range(len(names), rows * columns):
        axes[k // columns, k % columns].set_visible(False)
    return save_figure(fig, path)
