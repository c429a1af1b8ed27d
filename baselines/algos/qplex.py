"""QPLEX (Wang et al. 2021) with the settings of Hu et al. (docs/reference/algorithms.md §4.5, §5.5).

Hyperparameters (paper defaults = preset ``qplex``): Adam lr 1e-3, batch 128 of a 5000-episode
buffer, 8 episodes per iteration, TD(λ = 0.6), ε 1 -> 0.05 over 100k steps, GRU 64 (no LayerNorm /
orthogonal options), target copy every 200 episodes, clip 10, γ 0.99; mixer Hh 64, 4 kernels,
2-layer advantage hypernetworks of width 64, all four reference flags on.

Device-agnostic: every tensor is created on the device of the batch (the reference hard-codes
``.cuda()`` for the greedy one-hot, docs/reference/algorithms.md §11.1).
"""

from __future__ import annotations

from typing import Any

import torch
import torch.nn.functional as F

from baselines.common.exploration import masked_argmax
from baselines.common.value_based import ValueDecompositionAlgorithm


def masked_max(values: torch.Tensor, avail: torch.Tensor | None) -> torch.Tensor:
    """Max over the last axis among available actions (all actions when ``avail`` is None)."""
    if avail is None:
        return values.max(dim=-1).values
    return values.gather(-1, masked_argmax(values, avail).unsqueeze(-1)).squeeze(-1)


class QPLEX(ValueDecompositionAlgorithm):
    """Duplex-dueling factorisation ``Q_tot = Σ_i V'_i + Σ_i λ_i(s, u) A'_i`` with ``λ_i > 0``, ``A'_i <= 0`` (IGM).

    Args:
        hypernet_embed: Hh of the per-agent transformation (64).
        num_kernel: attention kernels K (4; the original paper used 10).
        adv_hypernet_layers, adv_hypernet_embed: 2, 64.
        is_minus_one, weighted_head, is_adv_attention, is_stop_gradient: the reference's flags (all True).
        mixing_embed_dim: accepted for preset compatibility, unused by QPLEX.
        (others): see :class:`~baselines.common.value_based.ValueDecompositionAlgorithm`.
    """

    algo_name = "qplex"
    mixer = "qplex"

    def __init__(
        self,
        policy: str | type = "RnnPolicy",
        env: Any = None,
        learning_rate: float | Any = 1e-3,
        *,
        hypernet_embed: int = 64,
        num_kernel: int = 4,
        adv_hypernet_layers: int = 2,
        adv_hypernet_embed: int = 64,
        is_minus_one: bool = True,
        weighted_head: bool = True,
        is_adv_attention: bool = True,
        is_stop_gradient: bool = True,
        mixing_embed_dim: int = 32,
        **kwargs: Any,
    ) -> None:
        kwargs.setdefault(
            "mixer_kwargs",
            dict(
                hypernet_embed=hypernet_embed,
                num_kernel=num_kernel,
                adv_hypernet_layers=adv_hypernet_layers,
                adv_hypernet_embed=adv_hypernet_embed,
                is_minus_one=is_minus_one,
                weighted_head=weighted_head,
                is_adv_attention=is_adv_attention,
                is_stop_gradient=is_stop_gradient,
            ),
        )
        super().__init__(policy, env, learning_rate, **kwargs)

    def _build_policy(self) -> None:
        self.mixer_kwargs["n_actions"] = self.n_actions
        super()._build_policy()

    def mixer_context(
        self, obs: torch.Tensor, states: torch.Tensor, agent_qs: torch.Tensor, actions: torch.Tensor, avail: torch.Tensor | None = None
    ) -> dict[str, torch.Tensor]:
        """``actions_onehot [..., N, A]`` of the joint action and ``max_qs [..., N]`` over available actions."""
        return {
            "actions_onehot": F.one_hot(actions, self.n_actions).to(agent_qs.dtype),  # on the device of `actions`
            "max_qs": masked_max(agent_qs.detach(), avail),
        }
