"""Deprecated path of :mod:`handyman.core.gestures` and :mod:`handyman.edges.library`."""

from handyman._moved import moved

moved(globals(), "handyman.core.gestures", "handyman.edges.library")
