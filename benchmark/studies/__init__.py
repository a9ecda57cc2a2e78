"""Measurement studies: evaluator speed, MOPSO overhead, calibration, grid convergence,
optimiser validation, and the independent NumPy rollout used as a baseline."""
