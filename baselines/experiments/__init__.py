"""Experiments: the matrix-game reproduction (sweeps and plots arrive with later issues)."""
