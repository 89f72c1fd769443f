"""Deprecated path of :mod:`handyman.apps.report` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.apps.report")
