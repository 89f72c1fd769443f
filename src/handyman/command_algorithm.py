"""Deprecated path of :mod:`handyman.core.recognizers.command` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.core.recognizers.command")
