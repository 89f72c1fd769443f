"""The master → slave link: the documented names of :mod:`handyman.core.link`,
kept at their old path.

The package moved to :mod:`handyman.core.link`; its submodules here are deprecated shims.
"""

from ..core.link import *  # noqa: F403
from ..core.link import __all__ as __all__
