"""Qatten (Yang et al. 2020) with the settings of Hu et al. (docs/reference/algorithms.md §4.4, §5.4).

Hyperparameters (paper defaults = preset ``qatten``): as QMIX — Adam lr 1e-3, batch 128 of a
5000-episode buffer, 8 episodes per iteration, TD(λ = 0.6), ε 1 -> 0.05 over 100k steps, GRU 64,
target copy every 200 episodes, clip 10, γ 0.99 — with the attention mixer: 4 heads, query
``S -> 64 -> 32``, keys ``d_e -> 32``, head weights ``S -> 64 -> 4`` (``|·|``), constant ``S -> 32 -> 1``.

The per-agent key features ``e_i`` come from the env's own tensors (``qatten_key_input``): the
agent's observation (default, any env) or the i-th ``agent_own_state_size`` slice of the state
(the SMAC layout, given explicitly; no environment is ever instantiated to find it).
"""

from __future__ import annotations

from typing import Any

import torch

from baselines.common.options import HYPERNET_EMBED, MIXING_EMBED_DIM, MONOTONIC, Option, choice, integer, unused
from baselines.common.value_based import ValueDecompositionAlgorithm

KEY_INPUTS = ("obs", "state_slice")


class Qatten(ValueDecompositionAlgorithm):
    """Multi-head attention mixing ``Q_tot = Σ_h w_h Σ_i λ_{h,i} Q_i + c(s)`` with ``w_h >= 0``.

    Options: the value-based ones and the attention mixer's below (the reference's key names;
    ``depp options qatten``).
    """

    algo_name = "qatten"
    mixer = "qatten"
    options = (
        choice(
            "qatten_key_input", "obs", "where each agent's key features come from: `obs` = its observation (any env); "
            "`state_slice` = the i-th block of `agent_own_state_size` entries of the state (the SMAC layout)",
            KEY_INPUTS, store=lambda v: v,
        ),
        Option(
            "agent_own_state_size", None, "the block size for `state_slice`, an int (never inferred by building an env)", "int | None",
            store=lambda v: v,
        ),
        integer("n_attention_head", 4, "attention heads"),
        integer("n_query_embedding_layer1", 64, "width Q1 of the query network's hidden layer"),
        integer("n_query_embedding_layer2", 32, "query size Q2"),
        integer("n_key_embedding_layer1", 32, "key size; must equal the query size"),
        integer("n_head_embedding_layer1", 64, "width of the head-weight network's hidden layer"),
        integer("n_head_embedding_layer2", 4, "outputs of the head-weight network; must equal n_attention_head"),
        integer("n_constrant_value", 32, "width C of the state-value network c(s) (the reference's spelling)"),
        Option("type", "weighted", "head weighting; only `weighted` (the reference's default) is supported", "str"),
        MONOTONIC.but(meaning="`|·|` on the head weights; False is the ablation"),
        unused(MIXING_EMBED_DIM, "Qatten"),
        unused(HYPERNET_EMBED, "Qatten"),
    )  # fmt: skip
    network_options = (
        "n_attention_head", "n_query_embedding_layer1", "n_query_embedding_layer2", "n_key_embedding_layer1",
        "n_head_embedding_layer1", "n_head_embedding_layer2", "n_constrant_value", "type", "monotonic",
    )  # fmt: skip

    def _apply_options(self, values: dict[str, Any]) -> None:
        size = values["agent_own_state_size"]
        if values["qatten_key_input"] == "state_slice" and (isinstance(size, bool) or not isinstance(size, int) or size < 1):
            raise ValueError(
                "Qatten: qatten_key_input='state_slice' needs agent_own_state_size as a positive int (the size of each agent's "
                f"slice of the state), got {size!r}; the library never instantiates an environment to derive it"
            )
        super()._apply_options(values)

    def _build_policy(self) -> None:
        if self.qatten_key_input == "obs":
            key_dim = self.obs_dim
        else:
            key_dim = int(self.agent_own_state_size)
            if self.n_agents * key_dim > self.state_dim:
                raise ValueError(f"Qatten: {self.n_agents} agents x agent_own_state_size {key_dim} exceeds the state size {self.state_dim}")
        self.mixer_kwargs["key_input_dim"] = key_dim
        super()._build_policy()

    def key_features(self, obs: torch.Tensor, states: torch.Tensor) -> torch.Tensor:
        """Per-agent key features ``e [..., N, d_e]`` from ``obs [..., N, O]`` or ``states [..., S]``."""
        if self.qatten_key_input == "obs":
            return obs
        k = int(self.agent_own_state_size)
        return states[..., : self.n_agents * k].reshape(*states.shape[:-1], self.n_agents, k)

    def mixer_context(
        self, obs: torch.Tensor, states: torch.Tensor, agent_qs: torch.Tensor, actions: torch.Tensor, avail: torch.Tensor | None = None
    ) -> dict[str, torch.Tensor]:
        """``agent_features [..., N, d_e]``, the attention keys' inputs."""
        return {"agent_features": self.key_features(obs, states)}
