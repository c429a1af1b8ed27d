"""QPLEX (Wang et al. 2021) with the settings of Hu et al. (docs/reference/algorithms.md §4.5, §5.5).

QMIX's training with the duplex-dueling mixer: a per-agent affine transform of the utilities,
values ``V'_i`` and advantages ``A'_i <= 0`` weighted by a joint-action attention ``λ_i > 0``
over ``num_kernel`` kernels. The sizes and flags (the paper's, preset ``qplex``) are listed by
``depp options qplex``.

Device-agnostic: every tensor is created on the device of the batch (the reference hard-codes
``.cuda()`` for the greedy one-hot, docs/reference/algorithms.md §11.1).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

from baselines.common.exploration import masked_argmax
from baselines.common.options import HYPERNET_EMBED, Option, flag, integer, is_flag
from baselines.common.value_based import ValueDecompositionAlgorithm


def masked_max(values: torch.Tensor, avail: torch.Tensor | None) -> torch.Tensor:
    """Max over the last axis among available actions (all actions when ``avail`` is None)."""
    if avail is None:
        return values.max(dim=-1).values
    return values.gather(-1, masked_argmax(values, avail).unsqueeze(-1)).squeeze(-1)


def _only_true(name: str) -> Option:
    """One of the reference's flags of which only True is implemented."""
    return flag(name, True, "the reference's flag; only True is implemented").but(
        allowed="True (False is not implemented)", check=lambda v: is_flag(v) and bool(v)
    )


class QPLEX(ValueDecompositionAlgorithm):
    """Duplex-dueling factorisation ``Q_tot = Σ_i V'_i + Σ_i λ_i(s, u) A'_i`` with ``λ_i > 0``, ``A'_i <= 0`` (IGM).

    Options: the value-based ones and the mixer's below (the reference's key names); ``depp options
    qplex`` lists them all, and the reference's aliases (``lr``, ...) are accepted.
    """

    algo_name = "qplex"
    mixer = "qplex"
    options = (
        HYPERNET_EMBED.but(meaning="width Hh of the per-agent transformation `w_i Q_i + v_i`"),
        integer("num_kernel", 4, "attention kernels K (the original paper used 10)", low=1),
        integer("adv_hypernet_layers", 2, "depth of the attention extractors", choices=(1, 2)),
        integer("adv_hypernet_embed", 64, "width of the attention extractors", low=1),
        _only_true("is_minus_one"),
        _only_true("weighted_head"),
        _only_true("is_adv_attention"),
        flag("is_stop_gradient", True, "the reference's flag: False lets gradients flow through the advantages"),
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
