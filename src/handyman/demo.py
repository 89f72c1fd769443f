"""Deprecated path of :mod:`handyman.apps.demo` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.apps.demo")
