"""Qatten (Yang et al. 2020) with the settings of Hu et al. (docs/reference/algorithms.md §4.4, §5.4).

QMIX's training with a multi-head attention mixer: per head, a query from the state and keys
from each agent's features give attention weights ``λ_{h,i}`` over the agents' utilities; the
heads are summed with weights ``w_h >= 0`` from the state (``|·|``; ``monotonic=False`` is the
ablation) and a state value ``c(s)`` is added. The sizes (the paper's, preset ``qatten``) are
listed by ``depp options qatten``.

The per-agent key features ``e_i`` come from the env's own tensors (``qatten_key_input``): the
agent's observation (default, any env) or the i-th ``agent_own_state_size`` slice of the state
(the SMAC layout, given explicitly; no environment is ever instantiated to find it).
"""

from __future__ import annotations

from typing import Any

import torch

from baselines.common.options import MONOTONIC, choice, integer
from baselines.common.value_based import ValueDecompositionAlgorithm

KEY_INPUTS = ("obs", "state_slice")


class Qatten(ValueDecompositionAlgorithm):
    """Multi-head attention mixing ``Q_tot = Σ_h w_h Σ_i λ_{h,i} Q_i + c(s)`` with ``w_h >= 0``.

    Options: the value-based ones and the attention mixer's below (the reference's key names);
    ``depp options qatten`` lists them all, and the reference's aliases (``lr``, ...) are accepted.
    """

    algo_name = "qatten"
    mixer = "qatten"
    options = (
        choice(
            "qatten_key_input", "obs", "where each agent's key features come from: `obs` = its observation (any env); "
            "`state_slice` = the i-th block of `agent_own_state_size` entries of the state (the SMAC layout)",
            KEY_INPUTS, store=lambda v: v,
        ),
        integer(
            "agent_own_state_size", None, "the block size for `state_slice` (never inferred by building an env)", low=1, keep=True,
        ),
        integer("n_attention_head", 4, "attention heads", low=1),
        integer("n_query_embedding_layer1", 64, "width Q1 of the query network's hidden layer", low=1),
        integer("n_query_embedding_layer2", 32, "query size Q2", low=1),
        integer("n_key_embedding_layer1", 32, "key size; must equal the query size", low=1),
        integer("n_head_embedding_layer1", 64, "width of the head-weight network's hidden layer", low=1),
        integer("n_head_embedding_layer2", 4, "outputs of the head-weight network; must equal n_attention_head", low=1),
        integer("n_constrant_value", 32, "width C of the state-value network c(s) (the reference's spelling)", low=1),
        choice("type", "weighted", "head weighting; only `weighted` (the reference's default) is implemented", ("weighted",)),
        MONOTONIC.but(meaning="`|·|` on the head weights; False is the ablation"),
    )  # fmt: skip
    network_options = (
        "n_attention_head", "n_query_embedding_layer1", "n_query_embedding_layer2", "n_key_embedding_layer1",
        "n_head_embedding_layer1", "n_head_embedding_layer2", "n_constrant_value", "type", "monotonic",
    )  # fmt: skip

    @classmethod
    def _check_combinations(cls, values: dict[str, Any], given: frozenset[str], owner: str) -> None:
        super()._check_combinations(values, given, owner)
        size = values["agent_own_state_size"]
        if values["qatten_key_input"] == "state_slice" and size is None:
            raise ValueError(
                f"{owner}: qatten_key_input='state_slice' needs agent_own_state_size as a positive int (the size of each agent's "
                f"slice of the state), got {size!r}; the library never instantiates an environment to derive it"
            )
        if values["mixer_kwargs"] is not None:
            return  # the mixer checks its own keywords
        for name, other in (("n_key_embedding_layer1", "n_query_embedding_layer2"), ("n_head_embedding_layer2", "n_attention_head")):
            if values[name] != values[other]:
                raise ValueError(f"{owner}: {name} ({values[name]}) must equal {other} ({values[other]})")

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
