"""VDN (Sunehag et al. 2018): ``Q_tot = Σ_i Q_i``, otherwise as QMIX (docs/reference/algorithms.md §5.2).

The values (preset ``vdn``, QMIX's) are listed by ``depp options vdn``.
"""

from __future__ import annotations

from baselines.common.value_based import ValueDecompositionAlgorithm


class VDN(ValueDecompositionAlgorithm):
    """Additive value decomposition: the shared TD(λ) step with the sum as the mixer."""

    algo_name = "vdn"
    mixer = "vdn"
