"""Deprecated path of :mod:`handyman.core.features` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.core.features")
