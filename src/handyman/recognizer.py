"""Deprecated path of :mod:`handyman.core.recognizers.fuzzy` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.core.recognizers.fuzzy", "handyman.core.recognizers")
