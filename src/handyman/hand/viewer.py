"""Deprecated path of :mod:`handyman.edges.mujoco.viewer` (kept for one release)."""

from handyman._moved import moved

moved(globals(), "handyman.edges.mujoco.viewer")

if __name__ == "__main__":
    from handyman.cli.viewer import main

    raise SystemExit(main())
