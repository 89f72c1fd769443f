"""Deprecated path of :mod:`handyman.core.sensors` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.core.sensors")
