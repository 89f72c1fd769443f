"""Deprecated path of :mod:`handyman.edges.glove.emulator` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.edges.glove.emulator")
