"""Deprecated path of :mod:`handyman.edges.mujoco.sim` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.edges.mujoco.sim")
