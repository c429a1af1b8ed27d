"""QPLEX (Wang et al. 2021) with the settings of Hu et al. (docs/reference/algorithms.md §4.5, §5.5).

Hyperparameters (paper defaults = preset ``qplex``): Adam lr 1e-3, batch 128 of a 5000-episode
buffer, 8 episodes per iteration, TD(λ = 0.6), ε 1 -> 0.05 over 100k steps, GRU 64 (no LayerNorm /
orthogonal options), target copy every 200 episodes, clip 10, γ 0.99; mixer Hh 64, 4 kernels,
2-layer advantage hypernetworks of width 64, all four reference flags on.

Device-agnostic: every tensor is created on the device of the batch (the reference hard-codes
``.cuda()`` for the greedy one-hot, docs/reference/algorithms.md §11.1).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

from baselines.common.exploration import masked_argmax
from baselines.common.options import HYPERNET_EMBED, MIXING_EMBED_DIM, flag, integer, unused
from baselines.common.value_based import ValueDecompositionAlgorithm


def masked_max(values: torch.Tensor, avail: torch.Tensor | None) -> torch.Tensor:
    """Max over the last axis among available actions (all actions when ``avail`` is None)."""
    if avail is None:
        return values.max(dim=-1).values
    return values.gather(-1, masked_argmax(values, avail).unsqueeze(-1)).squeeze(-1)


class QPLEX(ValueDecompositionAlgorithm):
    """Duplex-dueling factorisation ``Q_tot = Σ_i V'_i + Σ_i λ_i(s, u) A'_i`` with ``λ_i > 0``, ``A'_i <= 0`` (IGM).

    Options: the value-based ones and the mixer's below (the reference's key names; ``depp options qplex``).
    """

    algo_name = "qplex"
    mixer = "qplex"
    options = (
        HYPERNET_EMBED.but(meaning="width Hh of the per-agent transformation `w_i Q_i + v_i`"),
        integer("num_kernel", 4, "attention kernels K (the original paper used 10)"),
        integer("adv_hypernet_layers", 2, "depth of the attention extractors"),
        integer("adv_hypernet_embed", 64, "width of the attention extractors"),
        flag("is_minus_one", True, "the reference's flag; only True is implemented"),
        flag("weighted_head", True, "the reference's flag; only True is implemented"),
        flag("is_adv_attention", True, "the reference's flag; only True is implemented"),
        flag("is_stop_gradient", True, "the reference's flag: False lets gradients flow through the advantages"),
        unused(MIXING_EMBED_DIM, "QPLEX"),
    )
    network_options = (
        "hypernet_embed", "num_kernel", "adv_hypernet_layers", "adv_hypernet_embed",
        "is_minus_one", "weighted_head", "is_adv_attention", "is_stop_gradient",
    )  # fmt: skip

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
