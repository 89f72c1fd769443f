"""Deprecated path of :mod:`handyman.core.taskspace` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.core.taskspace")
