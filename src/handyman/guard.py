"""Deprecated path of :mod:`handyman.core.master.guard` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.core.master.guard")
