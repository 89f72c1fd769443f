"""Deprecated path of :mod:`handyman.edges.net.auth` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.edges.net.auth")
