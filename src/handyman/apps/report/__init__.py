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

The package: :mod:`.page` (the HTML page builder), :mod:`.figures` (matplotlib helpers
and figures), :mod:`.eval_page` and :mod:`.demo_page` (the two reports) and
:mod:`.summary` (``summary.md``).
"""

from .demo_page import write_demo_report
from .eval_page import write_eval_report
from .figures import (
    DOF_COLORS,
    new_figure,
    plot_gestures,
    plot_states,
    plot_task,
    plot_task_split,
    save_figure,
)
from .page import Page, format_value, lookup, provenance, write_json
from .summary import markdown_summary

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
    "plot_task_split",
    "provenance",
    "save_figure",
    "write_demo_report",
    "write_eval_report",
    "write_json",
]
