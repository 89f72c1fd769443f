"""Deprecated path of :mod:`handyman.apps.evaluation` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.apps.evaluation")
