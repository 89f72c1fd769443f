"""Deprecated path of :mod:`handyman.apps.experiments` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.apps.experiments")
