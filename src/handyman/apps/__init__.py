"""Applications on the core and edges: calibration, coach, evaluation metrics, experiments,
demo and report."""
