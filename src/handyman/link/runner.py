"""Deprecated path of :mod:`handyman.edges.loops.runner` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.edges.loops.runner", "handyman.core.master.session")
