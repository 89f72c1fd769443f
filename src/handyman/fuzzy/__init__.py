"""MATLAB-compatible fuzzy inference: the documented names of :mod:`handyman.core.fuzzy`,
kept at their old path.

The package moved to :mod:`handyman.core.fuzzy`; its submodules here are deprecated shims.
"""

from ..core.fuzzy import *  # noqa: F403
from ..core.fuzzy import __all__ as __all__
