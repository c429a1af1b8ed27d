"""QMIX (Rashid et al. 2018) with the finetuned settings of Hu et al. (docs/reference/algorithms.md §5.3).

Hyperparameters (paper defaults = preset ``qmix``): Adam, lr 1e-3, batch 128 of a 5000-episode
buffer, 8 episodes per iteration, TD(λ = 0.6), ε 1 -> 0.05 over 100k steps, GRU 64, mixer
E = 32 / Hh = 64 with ``abs`` weights (``monotonic=False`` is the ablation), target copy every
200 episodes, gradient clip 10, γ = 0.99.
"""

from __future__ import annotations

from baselines.common.options import HYPERNET_EMBED, MIXING_EMBED_DIM, MONOTONIC, POSITIVE
from baselines.common.value_based import ValueDecompositionAlgorithm


class QMIX(ValueDecompositionAlgorithm):
    """Monotonic value factorisation ``Q_tot = Mix(s, Q_1..Q_n)``, ``∂Q_tot/∂Q_i >= 0``.

    Options: the value-based ones and the mixer's below (``depp options qmix``); ``monotonic=False``
    removes ``|W|`` from the mixing weights (the paper's ablation).
    """

    algo_name = "qmix"
    mixer = "qmix"
    options = (MIXING_EMBED_DIM, HYPERNET_EMBED, MONOTONIC, POSITIVE)
    network_options = ("mixing_embed_dim", "hypernet_embed", "monotonic", "positive")
