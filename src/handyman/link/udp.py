"""Deprecated path of :mod:`handyman.edges.net.udp` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.edges.net.udp")
