"""Deprecated path of :mod:`handyman.core.fuzzy.system` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.core.fuzzy.system")
