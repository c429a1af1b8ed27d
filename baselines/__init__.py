"""depp-marl baselines: SB3-compatible cooperative MARL algorithms (IQL, VDN, QMIX, ...).

The algorithms arrive with later issues; for now the package carries the ``depp`` command line.
"""
