"""Deprecated path of :mod:`handyman.core.vocabulary` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.core.vocabulary")
