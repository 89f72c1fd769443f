"""The virtual operator: simulated subjects performing scenarios (the data stay in ``data/``)."""
