"""handyman: gesture-commanded task-space telemanipulation of a five-fingered robot hand.

The data flows glove → features → fuzzy engine → recognizer → master → displacement →
link codec → UDP → slave → hand controller → simulation → evaluation/report. The core
modules take values and return values; sockets, serial ports, files, clocks and MuJoCo
live in thin adapters at the edges.
"""

from __future__ import annotations

__version__ = "0.1.0"

from .core.fuzzy import FIS, MembershipFunction, Rule, Variable, load_fis, save_fis
from .edges import hands as _hands  # noqa: F401  (provides core's default hand)
from .edges.library import load_library
from .errors import HandymanError

__all__ = [
    "FIS",
    "HandymanError",
    "MembershipFunction",
    "Rule",
    "Variable",
    "__version__",
    "load_fis",
    "load_library",
    "save_fis",
]
