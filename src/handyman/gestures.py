"""Deprecated path of :mod:`handyman.core.gestures` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.core.gestures")
