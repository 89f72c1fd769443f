"""Deprecated path of :mod:`handyman.core.hand.kinematics` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.core.hand.kinematics")
