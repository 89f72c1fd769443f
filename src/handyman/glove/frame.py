"""Deprecated path of :mod:`handyman.core.frame` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.core.frame")
