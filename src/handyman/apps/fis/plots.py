"""The membership functions of every variable of a FIS, one figure each (needs matplotlib)."""

from __future__ import annotations

import re
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

import numpy as np

from ...errors import HandymanError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ...core.fuzzy.system import FIS

__all__ = ["PLOT_POINTS", "membership_figures"]

PLOT_POINTS = 1001  # samples per MF curve; smooth at any figure size
_UNSAFE_FILENAME = re.compile(r"[^A-Za-z0-9_.-]+")


def membership_figures(fis: FIS) -> Iterator[tuple[str, Figure]]:
    """(file name, figure) for every input, then every output of ``fis``: its sets with
    their labels. The name is ``input1-NAME.png`` (characters unsafe in a file name as _).

    Raises:
        HandymanError: matplotlib is not installed (the 'plots' extra).
    """
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError:
        raise HandymanError("plotting needs matplotlib: pip install 'handyman[plots]'") from None
    return _figures(fis, Figure, FigureCanvasAgg)  # fails here, before any figure, without it


def _figures(fis: FIS, figure: type[Figure], canvas: Any) -> Iterator[tuple[str, Figure]]:
    for kind, variables in (("input", fis.inputs), ("output", fis.outputs)):
        for i, var in enumerate(variables, start=1):
            fig = figure(figsize=(7, 3.5), layout="constrained")
            canvas(fig)
            ax = fig.add_subplot()
            lo, hi = var.range
            x = np.linspace(lo, hi, PLOT_POINTS)  # (PLOT_POINTS,)
            for mf in var.mfs:
                if mf.type == "constant":
                    ax.vlines(mf.params[0], 0, 1, linewidth=2, label=mf.name)
                    ax.annotate(mf.name, (mf.params[0], 1.0), ha="center", va="bottom")
                elif mf.type == "linear":
                    coeffs = " ".join(f"{p:g}" for p in mf.params)
                    ax.plot([], [], " ", label=f"{mf.name}: linear [{coeffs}]")
                else:
                    y = mf(x)
                    (curve,) = ax.plot(x, y, label=mf.name)
                    top = np.flatnonzero(y == y.max())  # label the middle of a plateau
                    ax.annotate(
                        mf.name,
                        (float(x[top].mean()), float(y.max())),
                        ha="center",
                        va="bottom",
                        color=curve.get_color(),
                    )
            ax.set_xlim(lo, hi)
            ax.set_ylim(-0.02, 1.12)
            ax.set_xlabel(var.name)
            ax.set_ylabel("membership")
            ax.set_title(f"{fis.name}: {kind} {i} '{var.name}'")
            if var.mfs:
                ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize="small")
            yield f"{kind}{i}-{_UNSAFE_FILENAME.sub('_', var.name)}.png", fig
