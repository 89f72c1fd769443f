"""Deprecated path of :mod:`handyman.edges.glove.health` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.edges.glove.health")
