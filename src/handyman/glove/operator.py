"""Deprecated path of :mod:`handyman.sim.operator` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.sim.operator")
