"""Deprecated path of :mod:`handyman.apps.calibration` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.apps.calibration")
