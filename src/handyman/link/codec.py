"""Deprecated path of :mod:`handyman.core.link.codec` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.core.link.codec")
