"""Deprecated path of :mod:`handyman.edges.glove.recording` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.edges.glove.recording")
