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

from baselines.common.value_based import ValueDecompositionAlgorithm

KEY_INPUTS = ("obs", "state_slice")


class Qatten(ValueDecompositionAlgorithm):
    """Multi-head attention mixing ``Q_tot = Σ_h w_h Σ_i λ_{h,i} Q_i + c(s)`` with ``w_h >= 0``.

    Args:
        qatten_key_input: ``"obs"`` (``e_i = o_t^i``) or ``"state_slice"`` (``e_i`` = the i-th
            ``agent_own_state_size`` entries of the state).
        agent_own_state_size: k for ``"state_slice"`` (an int; ``n·k`` must not exceed the state size).
        n_attention_head, n_query_embedding_layer1, n_query_embedding_layer2, n_key_embedding_layer1,
        n_head_embedding_layer1, n_head_embedding_layer2, n_constrant_value, type: the mixer's sizes
            (the reference's key names; defaults 4, 64, 32, 32, 64, 4, 32, ``"weighted"``).
        monotonic: ``|·|`` on the head weights (True); False is the ablation.
        mixing_embed_dim, hypernet_embed: accepted for preset compatibility, unused by Qatten.
        (others): see :class:`~baselines.common.value_based.ValueDecompositionAlgorithm`.
    """

    algo_name = "qatten"
    mixer = "qatten"

    def __init__(
        self,
        policy: str | type = "RnnPolicy",
        env: Any = None,
        learning_rate: float | Any = 1e-3,
        *,
        qatten_key_input: str = "obs",
        agent_own_state_size: int | None = None,
        n_attention_head: int = 4,
        n_query_embedding_layer1: int = 64,
        n_query_embedding_layer2: int = 32,
        n_key_embedding_layer1: int = 32,
        n_head_embedding_layer1: int = 64,
        n_head_embedding_layer2: int = 4,
        n_constrant_value: int = 32,
        type: str = "weighted",  # noqa: A002 - the reference's key name
        monotonic: bool = True,
        mixing_embed_dim: int = 32,
        hypernet_embed: int = 64,
        **kwargs: Any,
    ) -> None:
        if qatten_key_input not in KEY_INPUTS:
            raise ValueError(f"Qatten: qatten_key_input must be one of {KEY_INPUTS}, got {qatten_key_input!r}")
        if qatten_key_input == "state_slice" and (
            isinstance(agent_own_state_size, bool) or not isinstance(agent_own_state_size, int) or agent_own_state_size < 1
        ):
            raise ValueError(
                "Qatten: qatten_key_input='state_slice' needs agent_own_state_size as a positive int (the size of each agent's "
                f"slice of the state), got {agent_own_state_size!r}; the library never instantiates an environment to derive it"
            )
        self.qatten_key_input = qatten_key_input
        self.agent_own_state_size = agent_own_state_size
        kwargs.setdefault(
            "mixer_kwargs",
            dict(
                n_attention_head=n_attention_head,
                n_query_embedding_layer1=n_query_embedding_layer1,
                n_query_embedding_layer2=n_query_embedding_layer2,
                n_key_embedding_layer1=n_key_embedding_layer1,
                n_head_embedding_layer1=n_head_embedding_layer1,
                n_head_embedding_layer2=n_head_embedding_layer2,
                n_constrant_value=n_constrant_value,
                type=type,
                monotonic=monotonic,
            ),
        )
        super().__init__(policy, env, learning_rate, **kwargs)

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
