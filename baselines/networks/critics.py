"""Centralised critics of the actor-critic algorithms (docs/reference/algorithms.md §4.7-4.10).

Every critic reads per-agent observations, the state and an action vector per agent ``p^i``
(one-hot of the taken action, the policy's probabilities, or a continuous action), so the same
module evaluates stored joint actions (critic update) and policy distributions (actor update).
"""

from __future__ import annotations

import torch
from torch import nn

from baselines.networks.mixers import QMixer


class RIITCritic(nn.Module):
    """RIIT's monotonic mixing critic (docs/reference/algorithms.md §4.8).

    Per agent, with shared parameters: ``Q_i = MLP([o^i, onehot(i)?, p^i])`` with
    ``Linear(O + n + A, Hc) -> ReLU -> Linear(Hc, Hc) -> ReLU -> Linear(Hc, 1)``; then
    ``Q_tot = QMixer(s, [Q_i]_i)`` (1 hypernet layer, E = 32, ``pos = |·|``; ``monotonic=False`` is
    the paper's ablation).

    Args:
        n_agents, obs_dim, action_dim, state_dim: n, O, A (or the continuous action size), S.
        critic_hidden_dim: Hc (128).
        obs_agent_id: append the agent id one-hot.
        mixing_embed_dim, hypernet_embed, hypernet_layers, monotonic, positive: the QMixer's.
    """

    def __init__(
        self,
        n_agents: int,
        obs_dim: int,
        action_dim: int,
        state_dim: int,
        critic_hidden_dim: int = 128,
        obs_agent_id: bool = True,
        mixing_embed_dim: int = 32,
        hypernet_embed: int = 64,
        hypernet_layers: int = 1,
        monotonic: bool = True,
        positive: str = "abs",
    ) -> None:
        super().__init__()
        self.n_agents, self.obs_dim, self.action_dim = int(n_agents), int(obs_dim), int(action_dim)
        self.obs_agent_id = bool(obs_agent_id)
        in_dim = self.obs_dim + (self.n_agents if self.obs_agent_id else 0) + self.action_dim
        Hc = int(critic_hidden_dim)
        self.agent_q = nn.Sequential(nn.Linear(in_dim, Hc), nn.ReLU(), nn.Linear(Hc, Hc), nn.ReLU(), nn.Linear(Hc, 1))
        self.mixer = QMixer(self.n_agents, state_dim, mixing_embed_dim, hypernet_embed, hypernet_layers, monotonic, positive)
        self.register_buffer("_agent_ids", torch.eye(self.n_agents), persistent=False)

    def agent_values(self, obs: torch.Tensor, action_vecs: torch.Tensor) -> torch.Tensor:
        """``Q_i [..., N]`` from ``obs [..., N, O]`` and ``action_vecs [..., N, A]``."""
        parts = [obs, action_vecs.to(obs.dtype)]
        if self.obs_agent_id:
            parts.insert(1, self._agent_ids.expand(*obs.shape[:-1], self.n_agents))
        return self.agent_q(torch.cat(parts, dim=-1)).squeeze(-1)

    def forward(self, obs: torch.Tensor, states: torch.Tensor, action_vecs: torch.Tensor) -> torch.Tensor:
        """``Q_tot [...]`` of ``obs [..., N, O]``, ``states [..., S]`` and ``action_vecs [..., N, A]``."""
        return self.mixer(self.agent_values(obs, action_vecs), states)


class VMIXValueMixer(QMixer):
    """VMIX's value mixer (docs/reference/algorithms.md §4.10): ``V_tot(s) = QMixer(s, [V_i]_i)``.

    2 hypernet layers, E = 32, Hh = 64, ``pos = |·|`` (``monotonic=False`` is the paper's ablation).
    ``obs_dim`` and ``action_dim`` are accepted for the common critic signature and unused.
    """

    def __init__(
        self,
        n_agents: int,
        obs_dim: int,
        action_dim: int,
        state_dim: int,
        mixing_embed_dim: int = 32,
        hypernet_embed: int = 64,
        hypernet_layers: int = 2,
        monotonic: bool = True,
        positive: str = "abs",
    ) -> None:
        super().__init__(n_agents, state_dim, mixing_embed_dim, hypernet_embed, hypernet_layers, monotonic, positive)


class LICACritic(nn.Module):
    """LICA's policy-mixing critic (docs/reference/algorithms.md §4.7): non-monotonic, hypernetworks on the state.

    With ``p ∈ R^{n·A}`` the concatenated per-agent action vectors (one-hots or probabilities):
    ``W1 = reshape(Linear(S, Hl) -> ReLU -> Linear(Hl, n·A·E_L))``, ``b1 = Linear(S, E_L)``,
    ``h = ReLU(p · W1 + b1)``, ``w2 = Linear(S, Hl) -> ReLU -> Linear(Hl, E_L)``,
    ``b2 = Linear(S, Hl) -> ReLU -> Linear(Hl, 1)`` and ``Q(s, p) = h · w2 + b2`` (no absolute values).
    ``obs_dim`` is accepted for the common critic signature and unused (the critic reads the state).

    Args:
        lica_mixing_embed_dim: E_L (64); hypernet_embed_dim: Hl (64).
    """

    def __init__(
        self, n_agents: int, obs_dim: int, action_dim: int, state_dim: int, lica_mixing_embed_dim: int = 64, hypernet_embed_dim: int = 64
    ) -> None:
        super().__init__()
        self.n_agents, self.action_dim, self.state_dim = int(n_agents), int(action_dim), int(state_dim)
        self.embed_dim = E = int(lica_mixing_embed_dim)
        Hl, S, P = int(hypernet_embed_dim), self.state_dim, self.n_agents * self.action_dim
        self.hyper_w_1 = nn.Sequential(nn.Linear(S, Hl), nn.ReLU(), nn.Linear(Hl, P * E))
        self.hyper_b_1 = nn.Linear(S, E)
        self.hyper_w_final = nn.Sequential(nn.Linear(S, Hl), nn.ReLU(), nn.Linear(Hl, E))
        self.hyper_b_2 = nn.Sequential(nn.Linear(S, Hl), nn.ReLU(), nn.Linear(Hl, 1))

    def forward(self, obs: torch.Tensor | None, states: torch.Tensor, action_vecs: torch.Tensor) -> torch.Tensor:
        """``Q [...]`` of ``states [..., S]`` and ``action_vecs [..., N, A]``."""
        lead = states.shape[:-1]
        s = states.reshape(-1, self.state_dim)
        p = action_vecs.reshape(-1, 1, self.n_agents * self.action_dim).to(s.dtype)  # [M, 1, n·A]
        w1 = self.hyper_w_1(s).view(-1, self.n_agents * self.action_dim, self.embed_dim)  # [M, n·A, E_L]
        h = torch.relu(torch.bmm(p, w1) + self.hyper_b_1(s).unsqueeze(1))  # [M, 1, E_L]
        w2 = self.hyper_w_final(s).unsqueeze(-1)  # [M, E_L, 1]
        return (torch.bmm(h, w2).view(-1) + self.hyper_b_2(s).view(-1)).view(lead)


class DOPCritic(nn.Module):
    """DOP's decomposed critic (docs/reference/algorithms.md §4.9).

    Per agent, with shared parameters, on ``[s, o^i, onehot(i)]``:
    ``Linear(S + O + n, Hd) -> ReLU -> Linear(Hd, Hd) -> ReLU``, heads ``v = Linear(Hd, 1)`` and
    ``a = Linear(Hd, A)``, ``Q_i(·) = a + v`` (no mean subtraction); ``Q_tot = QMixer(s, [Q_i(u^i)]_i)``
    (1 hypernet layer, E 32). Called on action vectors ``p^i`` it mixes ``Σ_a p^i(a) Q_i(a)``: one-hots
    give ``Q_tot(s, u)``, the policy gives the expected value ``E`` of the tree-backup targets.

    Args:
        critic_hidden_dim: Hd (256); mixing_embed_dim / hypernet_embed / hypernet_layers: the QMixer's.
    """

    def __init__(
        self,
        n_agents: int,
        obs_dim: int,
        action_dim: int,
        state_dim: int,
        critic_hidden_dim: int = 256,
        mixing_embed_dim: int = 32,
        hypernet_embed: int = 64,
        hypernet_layers: int = 1,
    ) -> None:
        super().__init__()
        self.n_agents, self.state_dim = int(n_agents), int(state_dim)
        Hd = int(critic_hidden_dim)
        self.body = nn.Sequential(nn.Linear(state_dim + obs_dim + n_agents, Hd), nn.ReLU(), nn.Linear(Hd, Hd), nn.ReLU())
        self.v = nn.Linear(Hd, 1)
        self.a = nn.Linear(Hd, int(action_dim))
        self.mixer = QMixer(self.n_agents, state_dim, mixing_embed_dim, hypernet_embed, hypernet_layers, True, "abs")
        self.register_buffer("_agent_ids", torch.eye(self.n_agents), persistent=False)

    def agent_qs(self, obs: torch.Tensor, states: torch.Tensor) -> torch.Tensor:
        """``Q_i(·) [..., N, A]`` from ``obs [..., N, O]`` and ``states [..., S]``."""
        s = states.unsqueeze(-2).expand(*obs.shape[:-1], self.state_dim).to(obs.dtype)
        h = self.body(torch.cat([s, obs, self._agent_ids.expand(*obs.shape[:-1], self.n_agents)], dim=-1))
        return self.a(h) + self.v(h)

    def forward(self, obs: torch.Tensor, states: torch.Tensor, action_vecs: torch.Tensor) -> torch.Tensor:
        """``Q_tot [...] = Mix(s, [Σ_a p^i(a) Q_i(a)]_i)``."""
        chosen = (self.agent_qs(obs, states) * action_vecs.to(obs.dtype)).sum(-1)  # [..., N]
        return self.mixer(chosen, states)


#: critic name -> class
CRITICS: dict[str, type[nn.Module]] = {"riit": RIITCritic, "vmix": VMIXValueMixer, "lica": LICACritic, "dop": DOPCritic}


def build_critic(name: str, n_agents: int, obs_dim: int, action_dim: int, state_dim: int, **kwargs) -> nn.Module:
    """Instantiate critic ``name`` of :data:`CRITICS`."""
    if name not in CRITICS:
        raise ValueError(f"unknown critic {name!r}; known: {sorted(CRITICS)}")
    return CRITICS[name](n_agents, obs_dim, action_dim, state_dim, **kwargs)
