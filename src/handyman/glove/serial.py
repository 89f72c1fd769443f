"""Deprecated path of :mod:`handyman.edges.glove.serial` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.edges.glove.serial")
