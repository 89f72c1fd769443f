"""Deprecated path of :mod:`handyman.core.fuzzy.fisfile` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.core.fuzzy.fisfile")
