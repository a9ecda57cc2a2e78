"""Experiments: validated configuration, the per-run executor and the campaign engine."""
