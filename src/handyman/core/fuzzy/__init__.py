"""MATLAB-compatible fuzzy inference: data model, membership functions, engine, ``.fis`` I/O."""

from .engine import Engine, Explanation
from .fisfile import dumps_fis, load_fis, loads_fis, save_fis
from .system import FIS, MembershipFunction, Rule, Variable

__all__ = [
    "FIS",
    "Engine",
    "Explanation",
    "MembershipFunction",
    "Rule",
    "Variable",
    "dumps_fis",
    "load_fis",
    "loads_fis",
    "save_fis",
]
