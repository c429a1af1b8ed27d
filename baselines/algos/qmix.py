"""QMIX (Rashid et al. 2018) with the finetuned settings of Hu et al. (docs/reference/algorithms.md §5.3).

Hyperparameters (paper defaults = preset ``qmix``): Adam, lr 1e-3, batch 128 of a 5000-episode
buffer, 8 episodes per iteration, TD(λ = 0.6), ε 1 -> 0.05 over 100k steps, GRU 64, mixer
E = 32 / Hh = 64 with ``abs`` weights (``monotonic=False`` is the ablation), target copy every
200 episodes, gradient clip 10, γ = 0.99.
"""

from __future__ import annotations

from typing import Any

from baselines.common.value_based import ValueDecompositionAlgorithm


class QMIX(ValueDecompositionAlgorithm):
    """Monotonic value factorisation ``Q_tot = Mix(s, Q_1..Q_n)``, ``∂Q_tot/∂Q_i >= 0``.

    Args:
        mixing_embed_dim: E (32; 64 in ``qmix_large``).
        hypernet_embed: Hh (64; 256 in ``qmix_large``).
        monotonic: keep ``pos(W) = |W|`` on the mixing weights (True); False removes it (ablation).
        positive: ``"abs"`` (default), ``"softplus"`` or ``"quadratic"``.
        (others): see :class:`~baselines.common.value_based.ValueDecompositionAlgorithm`.
    """

    algo_name = "qmix"
    mixer = "qmix"

    def __init__(
        self,
        policy: str | type = "RnnPolicy",
        env: Any = None,
        learning_rate: float | Any = 1e-3,
        *,
        mixing_embed_dim: int = 32,
        hypernet_embed: int = 64,
        monotonic: bool = True,
        positive: str = "abs",
        **kwargs: Any,
    ) -> None:
        kwargs.setdefault(
            "mixer_kwargs", dict(mixing_embed_dim=mixing_embed_dim, hypernet_embed=hypernet_embed, monotonic=monotonic, positive=positive)
        )
        super().__init__(policy, env, learning_rate, **kwargs)
