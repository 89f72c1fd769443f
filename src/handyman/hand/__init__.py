"""The robot side's hand: the documented names of :mod:`handyman.core.hand`,
kept at their old path.

The package moved to :mod:`handyman.core.hand`; its submodules here are deprecated shims.
"""

from ..core.hand import *  # noqa: F403
from ..core.hand import __all__ as __all__
