"""Mixing networks: ``Q_tot = Mix(s, Q_1..Q_n)`` (algorithms.md §4).

Every mixer has the call signature ``mixer(qs [..., n], states [..., S]) -> q_tot [...]``, so an
algorithm of a later issue plugs in by registering its class in :data:`MIXERS`.
"""

from __future__ import annotations

from collections.abc import Callable

import torch
import torch.nn.functional as F
from torch import nn


def positive_map(name: str, monotonic: bool = True, beta: float = 1.0) -> Callable[[torch.Tensor], torch.Tensor]:
    """The map applied to hypernetwork weights: ``abs`` (default), ``softplus`` or ``quadratic`` (½x²).

    With ``monotonic=False`` (the ablation switch) the identity is returned whatever ``name`` is.
    """
    if not monotonic:
        return lambda w: w
    if name == "abs":
        return torch.abs
    if name == "softplus":
        return lambda w: F.softplus(w, beta=beta)
    if name == "quadratic":
        return lambda w: 0.5 * w * w
    raise ValueError(f"unknown positive map {name!r}; use 'abs', 'softplus' or 'quadratic'")


class VDNMixer(nn.Module):
    """VDN: ``Q_tot = Σ_i Q_i`` (no parameters, the state is ignored)."""

    def __init__(self, n_agents: int, state_dim: int, **_: object) -> None:
        super().__init__()
        self.n_agents = int(n_agents)
        self.state_dim = int(state_dim)

    def forward(self, qs: torch.Tensor, states: torch.Tensor | None = None) -> torch.Tensor:
        return qs.sum(dim=-1)


class QMIXMixer(nn.Module):
    """QMIX mixer, finetuned layout (algorithms.md §4.2).

    ``W1 = hyper_w1(s)`` (``Linear(S, Hh) -> ReLU -> Linear(Hh, n·E)``), ``b1 = Linear(S, E)``,
    ``W2 = hyper_w2(s)`` (``Linear(S, Hh) -> ReLU -> Linear(Hh, E)``), ``b2 = Linear(S, E) -> ReLU -> Linear(E, 1)``;
    ``Q_tot = ELU(q · pos(W1) + b1) · pos(W2) + b2``.

    Args:
        n_agents, state_dim: n and S.
        mixing_embed_dim: E (32; 64 in ``qmix_large``).
        hypernet_embed: Hh (64; 256 in ``qmix_large``).
        monotonic: apply ``pos`` to the weights (True); False is the paper's ablation.
        positive: the positive map, ``"abs"`` (default), ``"softplus"`` or ``"quadratic"``.
        softplus_beta: β of the softplus map.
    """

    def __init__(
        self,
        n_agents: int,
        state_dim: int,
        mixing_embed_dim: int = 32,
        hypernet_embed: int = 64,
        monotonic: bool = True,
        positive: str = "abs",
        softplus_beta: float = 1.0,
    ) -> None:
        super().__init__()
        n, S, E, Hh = int(n_agents), int(state_dim), int(mixing_embed_dim), int(hypernet_embed)
        self.n_agents, self.state_dim, self.embed_dim = n, S, E
        self.monotonic = bool(monotonic)
        self.pos = positive_map(positive, monotonic, softplus_beta)
        self.hyper_w1 = nn.Sequential(nn.Linear(S, Hh), nn.ReLU(), nn.Linear(Hh, n * E))
        self.hyper_b1 = nn.Linear(S, E)
        self.hyper_w2 = nn.Sequential(nn.Linear(S, Hh), nn.ReLU(), nn.Linear(Hh, E))
        self.hyper_b2 = nn.Sequential(nn.Linear(S, E), nn.ReLU(), nn.Linear(E, 1))

    def forward(self, qs: torch.Tensor, states: torch.Tensor) -> torch.Tensor:
        lead = qs.shape[:-1]
        q = qs.reshape(-1, 1, self.n_agents)  # [M, 1, n]
        s = states.reshape(-1, self.state_dim).to(q.dtype)  # [M, S]
        w1 = self.pos(self.hyper_w1(s)).view(-1, self.n_agents, self.embed_dim)  # [M, n, E]
        b1 = self.hyper_b1(s).view(-1, 1, self.embed_dim)  # [M, 1, E]
        hidden = F.elu(torch.bmm(q, w1) + b1)  # [M, 1, E]
        w2 = self.pos(self.hyper_w2(s)).view(-1, self.embed_dim, 1)  # [M, E, 1]
        b2 = self.hyper_b2(s).view(-1, 1, 1)  # [M, 1, 1]
        return (torch.bmm(hidden, w2) + b2).view(lead)


#: mixers by name; issues 8 and 9 add "qatten", "qplex", "qmixer", ...
MIXERS: dict[str, type[nn.Module]] = {"vdn": VDNMixer, "qmix": QMIXMixer}


def build_mixer(name: str | None, n_agents: int, state_dim: int, **kwargs) -> nn.Module | None:
    """Instantiate mixer ``name`` (None: no mixer, as in IQL)."""
    if name is None:
        return None
    if name not in MIXERS:
        raise ValueError(f"unknown mixer {name!r}; known: {sorted(MIXERS)}")
    return MIXERS[name](n_agents, state_dim, **kwargs)
