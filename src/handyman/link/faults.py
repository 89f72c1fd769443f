"""Deprecated path of :mod:`handyman.core.link.faults` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.core.link.faults", "handyman.apps.reliability")
