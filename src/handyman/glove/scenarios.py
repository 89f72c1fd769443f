"""Deprecated path of :mod:`handyman.sim.scenarios` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.sim.scenarios")
