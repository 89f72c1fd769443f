"""Glove input: the documented names of :mod:`handyman.edges.glove`,
kept at their old path.

The package moved to :mod:`handyman.edges.glove`; its submodules here are deprecated shims.
"""

from ..edges.glove import *  # noqa: F403
from ..edges.glove import __all__ as __all__
