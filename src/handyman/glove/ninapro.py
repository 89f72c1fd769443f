"""Deprecated path of :mod:`handyman.edges.glove.ninapro` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.edges.glove.ninapro")
