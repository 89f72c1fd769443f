"""Deprecated path of :mod:`handyman.apps.coach` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.apps.coach")
