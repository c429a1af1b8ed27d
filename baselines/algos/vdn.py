"""VDN (Sunehag et al. 2018): ``Q_tot = Σ_i Q_i``, otherwise as QMIX (docs/reference/algorithms.md §5.2).

Hyperparameters (preset ``vdn``): as QMIX — Adam lr 1e-3, batch 128 / buffer 5000, TD(λ = 0.6),
ε over 100k steps, GRU 64, target copy every 200 episodes.
"""

from __future__ import annotations

from baselines.common.value_based import ValueDecompositionAlgorithm


class VDN(ValueDecompositionAlgorithm):
    """Additive value decomposition: the shared TD(λ) step with the sum as the mixer."""

    algo_name = "vdn"
    mixer = "vdn"
