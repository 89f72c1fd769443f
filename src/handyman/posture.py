"""Deprecated path of :mod:`handyman.core.posture` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.core.posture")
