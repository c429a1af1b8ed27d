"""VDN (Sunehag et al. 2018): ``Q_tot = Σ_i Q_i``, otherwise as QMIX (docs/reference/algorithms.md §5.2).

Hyperparameters (preset ``vdn``): as QMIX — Adam lr 1e-3, batch 128 / buffer 5000, TD(λ = 0.6),
ε over 100k steps, GRU 64, target copy every 200 episodes.
"""

from __future__ import annotations

from typing import Any

from baselines.algos.qmix import QMIX
from baselines.common.value_based import ValueDecompositionAlgorithm


class VDN(QMIX):
    """Additive value decomposition; ``train()`` is QMIX's with the sum as the mixer."""

    algo_name = "vdn"
    mixer = "vdn"

    def __init__(self, policy: str | type = "RnnPolicy", env: Any = None, learning_rate: float | Any = 1e-3, **kwargs: Any) -> None:
        kwargs.setdefault("mixer_kwargs", {})
        ValueDecompositionAlgorithm.__init__(self, policy, env, learning_rate, **kwargs)
