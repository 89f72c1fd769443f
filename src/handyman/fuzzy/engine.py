"""Deprecated path of :mod:`handyman.core.fuzzy.engine` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.core.fuzzy.engine")
