"""Deprecated path of :mod:`handyman.core.slave` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.core.slave")
