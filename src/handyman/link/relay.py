"""Deprecated path of :mod:`handyman.edges.net.relay` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.edges.net.relay")
