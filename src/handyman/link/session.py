"""Deprecated path of :mod:`handyman.core.master.session` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.core.master.session")
