"""What ``handyman fis`` does with a FIS, apart from reading and writing files.

:mod:`.lint` finds what is legal but probably wrong and summarises a FIS, :mod:`.table`
reads the input CSV of ``fis eval`` and writes its output CSV, :mod:`.plots` draws the
membership functions of every variable.
"""

from __future__ import annotations

from .lint import findings, summary
from .plots import PLOT_POINTS, membership_figures
from .table import parse_inputs, write_outputs

__all__ = [
    "PLOT_POINTS",
    "findings",
    "membership_figures",
    "parse_inputs",
    "summary",
    "write_outputs",
]
