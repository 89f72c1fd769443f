"""The master and slave loops: clock, glove, logs, signals (:mod:`~handyman.edges.loops.runner`)."""
