"""The MuJoCo hand: simulation, PNG snapshots and the live view (the ``sim`` extra)."""
