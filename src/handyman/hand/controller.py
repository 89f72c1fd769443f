"""Deprecated path of :mod:`handyman.core.hand.controller` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.core.hand.controller")
