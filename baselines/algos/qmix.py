"""QMIX (Rashid et al. 2018) with the finetuned settings of Hu et al. (docs/reference/algorithms.md §5.3).

A monotonic mixer over the agents' utilities: hypernetworks on the state give the mixing weights,
kept non-negative by ``positive`` (``abs``; ``monotonic=False`` is the ablation), so that
``∂Q_tot/∂Q_i >= 0``. The values (the paper's finetuned ones, preset ``qmix``) are listed by
``depp options qmix``.
"""

from __future__ import annotations

from baselines.common.options import HYPERNET_EMBED, MIXING_EMBED_DIM, MONOTONIC, POSITIVE
from baselines.common.value_based import ValueDecompositionAlgorithm


class QMIX(ValueDecompositionAlgorithm):
    """Monotonic value factorisation ``Q_tot = Mix(s, Q_1..Q_n)``, ``∂Q_tot/∂Q_i >= 0``.

    Options: the value-based ones and the mixer's below; ``depp options qmix`` lists them all, and
    the reference's key names (``lr``, ``rnn_hidden_dim``, ``batch_size_run``, ...) are accepted as
    aliases. ``monotonic=False`` removes ``|W|`` from the mixing weights (the paper's ablation).
    """

    algo_name = "qmix"
    mixer = "qmix"
    options = (MIXING_EMBED_DIM, HYPERNET_EMBED, MONOTONIC, POSITIVE)
    network_options = ("mixing_embed_dim", "hypernet_embed", "monotonic", "positive")
