"""Deprecated path of :mod:`handyman.core.fuzzy.membership` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.core.fuzzy.membership")
