"""Mixing networks: ``Q_tot = Mix(s, Q_1..Q_n)`` (docs/reference/algorithms.md §4).

Every mixer has the call signature ``mixer(qs [..., n], states [..., S], **context) -> q_tot [...]``,
so an algorithm plugs in by registering its class in :data:`MIXERS`. Mixers that need more than
the chosen utilities take it as keyword context: Qatten its per-agent key features
(``agent_features [..., n, d_e]``), QPLEX the joint action (``actions_onehot [..., n, A]``) and
the per-agent greedy values (``max_qs [..., n]``).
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


def fused_state_layers(states: torch.Tensor, layers: tuple[nn.Linear, ...]) -> tuple[torch.Tensor, ...]:
    """``(layer(states) for layer in layers)`` computed as one matrix product.

    The hypernetworks' first layers all read the same state; concatenating their weights on the
    fly (a copy of a few ``[out, S]`` matrices) turns several thin GEMMs into one wide one while
    the parameters, their names and the ``state_dict`` stay those of the separate layers.
    """
    weight = torch.cat([layer.weight for layer in layers])
    bias = torch.cat([layer.bias for layer in layers])
    return F.linear(states, weight, bias).split([layer.out_features for layer in layers], dim=-1)


def monotonic_mix(q: torch.Tensor, w1: torch.Tensor, b1: torch.Tensor, w2: torch.Tensor, b2: torch.Tensor) -> torch.Tensor:
    """``ELU(q · W1 + b1) · w2 + b2`` per row: ``q [M, n]``, ``W1 [M, n, E]``, ``b1 [M, E]``, ``w2 [M, E]``, ``b2 [M, 1]`` -> ``[M]``.

    Written as broadcast products and sums rather than ``bmm`` over ``M`` tiny matrices (``1 x n``
    times ``n x E``), which is several times slower on CPU for the small ``n`` and ``E`` of the mixers.
    """
    hidden = F.elu((q.unsqueeze(-1) * w1).sum(dim=1) + b1)  # [M, E]
    return (hidden * w2).sum(dim=-1) + b2.squeeze(-1)


class VDNMixer(nn.Module):
    """VDN: ``Q_tot = Σ_i Q_i`` (no parameters, the state is ignored)."""

    def __init__(self, n_agents: int, state_dim: int, **_: object) -> None:
        super().__init__()
        self.n_agents = int(n_agents)
        self.state_dim = int(state_dim)

    def forward(self, qs: torch.Tensor, states: torch.Tensor | None = None) -> torch.Tensor:
        return qs.sum(dim=-1)


class QMIXMixer(nn.Module):
    """QMIX mixer, finetuned layout (docs/reference/algorithms.md §4.2).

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
        q = qs.reshape(-1, self.n_agents)  # [M, n]
        s = states.reshape(-1, self.state_dim).to(q.dtype)  # [M, S]
        # the four layers reading s in one GEMM: b1, and the hidden layers of W1, W2 and b2
        b1, h_w1, h_w2, h_b2 = fused_state_layers(s, (self.hyper_b1, self.hyper_w1[0], self.hyper_w2[0], self.hyper_b2[0]))
        w1 = self.pos(self.hyper_w1[2](torch.relu(h_w1))).view(-1, self.n_agents, self.embed_dim)  # [M, n, E]
        w2 = self.pos(self.hyper_w2[2](torch.relu(h_w2)))  # [M, E]
        b2 = self.hyper_b2[2](torch.relu(h_b2))  # [M, 1]
        return monotonic_mix(q, w1, b1, w2, b2).view(lead)


class QMixer(nn.Module):
    """QMIX mixer, original layout (docs/reference/algorithms.md §4.3; used by WQMIX).

    ``hypernet_layers = 1``: ``hyper_w_1 = Linear(S, E·n)``, ``hyper_w_final = Linear(S, E)``;
    ``hypernet_layers = 2``: each is ``Linear(S, Hh) -> ReLU -> Linear(Hh, ·)``.
    ``hyper_b_1 = Linear(S, E)``, ``V(s) = Linear(S, E) -> ReLU -> Linear(E, 1)`` and
    ``Q_tot = ELU(q · pos(W1) + b1) · pos(W_final) + V(s)``.

    Args:
        n_agents, state_dim: n and S.
        mixing_embed_dim: E (32).
        hypernet_embed: Hh (64), used with 2 hypernet layers.
        hypernet_layers: 1 or 2.
        monotonic, positive, softplus_beta: as :class:`QMIXMixer`.
    """

    def __init__(
        self,
        n_agents: int,
        state_dim: int,
        mixing_embed_dim: int = 32,
        hypernet_embed: int = 64,
        hypernet_layers: int = 2,
        monotonic: bool = True,
        positive: str = "abs",
        softplus_beta: float = 1.0,
    ) -> None:
        super().__init__()
        n, S, E, Hh = int(n_agents), int(state_dim), int(mixing_embed_dim), int(hypernet_embed)
        self.n_agents, self.state_dim, self.embed_dim = n, S, E
        self.monotonic = bool(monotonic)
        self.pos = positive_map(positive, monotonic, softplus_beta)
        if hypernet_layers == 1:
            self.hyper_w_1: nn.Module = nn.Linear(S, E * n)
            self.hyper_w_final: nn.Module = nn.Linear(S, E)
        elif hypernet_layers == 2:
            self.hyper_w_1 = nn.Sequential(nn.Linear(S, Hh), nn.ReLU(), nn.Linear(Hh, E * n))
            self.hyper_w_final = nn.Sequential(nn.Linear(S, Hh), nn.ReLU(), nn.Linear(Hh, E))
        else:
            raise ValueError(f"QMixer: hypernet_layers must be 1 or 2, got {hypernet_layers!r}")
        self.hyper_b_1 = nn.Linear(S, E)
        self.V = nn.Sequential(nn.Linear(S, E), nn.ReLU(), nn.Linear(E, 1))

    def forward(self, qs: torch.Tensor, states: torch.Tensor) -> torch.Tensor:
        lead = qs.shape[:-1]
        q = qs.reshape(-1, self.n_agents)  # [M, n]
        s = states.reshape(-1, self.state_dim).to(q.dtype)  # [M, S]
        # every layer reading s in one GEMM (hyper_b_1, V's hidden layer, and W1 / W_final or their hidden layers)
        if isinstance(self.hyper_w_1, nn.Linear):  # hypernet_layers = 1
            b1, w1, w_final, h_v = fused_state_layers(s, (self.hyper_b_1, self.hyper_w_1, self.hyper_w_final, self.V[0]))
        else:
            b1, h_w1, h_wf, h_v = fused_state_layers(s, (self.hyper_b_1, self.hyper_w_1[0], self.hyper_w_final[0], self.V[0]))
            w1, w_final = self.hyper_w_1[2](torch.relu(h_w1)), self.hyper_w_final[2](torch.relu(h_wf))
        w1 = self.pos(w1).view(-1, self.n_agents, self.embed_dim)  # [M, n, E]
        v = self.V[2](torch.relu(h_v))  # [M, 1]
        return monotonic_mix(q, w1, b1, self.pos(w_final), v).view(lead)

    def credit_weights(self, states: torch.Tensor) -> torch.Tensor:
        """DOP's credits ``k_i(s) = Σ_e |W1|_{i,e} |W_final|_e / Σ_j Σ_e |W1|_{j,e} |W_final|_e`` (always ``|·|``), ``[..., n]``."""
        lead = states.shape[:-1]
        s = states.reshape(-1, self.state_dim)
        w1 = self.hyper_w_1(s).abs().view(-1, self.n_agents, self.embed_dim)  # [M, n, E]
        w_final = self.hyper_w_final(s).abs().view(-1, self.embed_dim, 1)  # [M, E, 1]
        k = torch.bmm(w1, w_final).squeeze(-1)  # [M, n]
        return (k / k.sum(-1, keepdim=True).clamp(min=1e-12)).view(*lead, self.n_agents)


class QattenMixer(nn.Module):
    """Qatten: multi-head attention over the agents' utilities (docs/reference/algorithms.md §4.4).

    Per head h: query ``q_h = Linear(S, Q1) -> ReLU -> Linear(Q1, Q2)`` of the state, keys
    ``k_{h,i} = Linear(d_e, Q2)`` of agent i's feature vector ``e_i``, attention
    ``λ_{h,i} = softmax_i(q_h · k_{h,i} / sqrt(Q2))`` and head value ``Q_h = Σ_i λ_{h,i} Q_i``.
    Head weights ``w = pos(Linear(S, W1) -> ReLU -> Linear(W1, N_h))(s)``, constant
    ``c(s) = Linear(S, C) -> ReLU -> Linear(C, 1)``, and ``Q_tot = Σ_h w_h Q_h + c(s)``.

    Args:
        n_agents, state_dim: n and S.
        key_input_dim: d_e, the size of each agent's key features (the observation size for
            ``qatten_key_input="obs"``, ``agent_own_state_size`` for ``"state_slice"``).
        n_attention_head: N_h (4).
        n_query_embedding_layer1, n_query_embedding_layer2: Q1, Q2 (64, 32).
        n_key_embedding_layer1: key size; must equal Q2 (32).
        n_head_embedding_layer1, n_head_embedding_layer2: W1 (64) and N_h again (4).
        n_constrant_value: C (32; the reference's spelling).
        monotonic: ``pos = |·|`` on the head weights (True); False is the ablation.
        type: only ``"weighted"`` (the reference's default) is supported.
    """

    def __init__(
        self,
        n_agents: int,
        state_dim: int,
        key_input_dim: int = 0,
        n_attention_head: int = 4,
        n_query_embedding_layer1: int = 64,
        n_query_embedding_layer2: int = 32,
        n_key_embedding_layer1: int = 32,
        n_head_embedding_layer1: int = 64,
        n_head_embedding_layer2: int = 4,
        n_constrant_value: int = 32,
        monotonic: bool = True,
        type: str = "weighted",  # noqa: A002 - the reference's key name
    ) -> None:
        super().__init__()
        n, S, H = int(n_agents), int(state_dim), int(n_attention_head)
        if key_input_dim < 1:
            raise ValueError(f"QattenMixer: key_input_dim (the per-agent feature size d_e) must be >= 1, got {key_input_dim!r}")
        if n_key_embedding_layer1 != n_query_embedding_layer2:
            raise ValueError(
                f"QattenMixer: n_key_embedding_layer1 ({n_key_embedding_layer1}) must equal n_query_embedding_layer2 "
                f"({n_query_embedding_layer2}): keys and queries are dotted"
            )
        if n_head_embedding_layer2 != H:
            raise ValueError(f"QattenMixer: n_head_embedding_layer2 ({n_head_embedding_layer2}) must equal n_attention_head ({H})")
        if type != "weighted":
            raise ValueError(f"QattenMixer: only type='weighted' is supported, got {type!r}")
        self.n_agents, self.state_dim, self.n_heads, self.key_input_dim = n, S, H, int(key_input_dim)
        self.embed_dim = int(n_query_embedding_layer2)
        self.monotonic = bool(monotonic)
        Q1, Q2 = int(n_query_embedding_layer1), self.embed_dim
        self.query = nn.ModuleList(nn.Sequential(nn.Linear(S, Q1), nn.ReLU(), nn.Linear(Q1, Q2)) for _ in range(H))
        self.key = nn.ModuleList(nn.Linear(self.key_input_dim, Q2) for _ in range(H))
        self.head_weights = nn.Sequential(nn.Linear(S, n_head_embedding_layer1), nn.ReLU(), nn.Linear(n_head_embedding_layer1, H))
        self.constant = nn.Sequential(nn.Linear(S, n_constrant_value), nn.ReLU(), nn.Linear(n_constrant_value, 1))

    def attention(self, states: torch.Tensor, agent_features: torch.Tensor) -> torch.Tensor:
        """``λ [M, N_h, n]``: per head, softmax over agents of ``q_h(s) · k_h(e_i) / sqrt(Q2)``."""
        s = states.reshape(-1, self.state_dim)  # [M, S]
        e = agent_features.reshape(-1, self.n_agents, self.key_input_dim).to(s.dtype)  # [M, n, d_e]
        queries = torch.stack([q(s) for q in self.query], dim=1)  # [M, N_h, Q2]
        keys = torch.stack([k(e) for k in self.key], dim=1)  # [M, N_h, n, Q2]
        logits = (keys @ queries.unsqueeze(-1)).squeeze(-1) / self.embed_dim**0.5  # [M, N_h, n]
        return torch.softmax(logits, dim=-1)

    def head_weight(self, states: torch.Tensor) -> torch.Tensor:
        """``w [M, N_h]``, non-negative when ``monotonic``."""
        w = self.head_weights(states.reshape(-1, self.state_dim))
        return w.abs() if self.monotonic else w

    def forward(self, qs: torch.Tensor, states: torch.Tensor, agent_features: torch.Tensor | None = None) -> torch.Tensor:
        if agent_features is None:
            raise ValueError("QattenMixer needs agent_features [..., n, d_e] (the per-agent key inputs)")
        lead = qs.shape[:-1]
        q = qs.reshape(-1, 1, self.n_agents)  # [M, 1, n]
        s = states.reshape(-1, self.state_dim).to(q.dtype)  # [M, S]
        lam = self.attention(s, agent_features)  # [M, N_h, n]
        head_qs = (lam * q).sum(dim=-1)  # [M, N_h]  Q_h = Σ_i λ_{h,i} Q_i
        q_tot = (self.head_weight(s) * head_qs).sum(dim=-1) + self.constant(s).squeeze(-1)  # [M]
        return q_tot.view(lead)


class QPLEXMixer(nn.Module):
    """QPLEX / DMAQ duplex-dueling mixer (docs/reference/algorithms.md §4.5).

    Transformation ``w_i(s) = |Linear(S, Hh) -> ReLU -> Linear(Hh, n)|_i + 1e-10``,
    ``v_i(s) = (Linear(S, Hh) -> ReLU -> Linear(Hh, n))_i``; ``Q'_i = w_i Q_i + v_i`` and
    ``V'_i = w_i max_a Q_i + v_i``. Joint-action attention over ``K`` kernels:
    ``λ_i(s, u) = Σ_k (|key_k(s)| + 1e-10) · σ(ag_k(s))_i · σ(ac_k([s, onehot(u)]))_i``.
    ``Q_tot = Σ_i Q'_i + Σ_i (λ_i − 1) · sg(Q'_i − V'_i)`` (= ``Σ V'_i + Σ λ_i A'_i``, ``A'_i <= 0``).

    Args:
        n_agents, state_dim: n and S.
        n_actions: A (the joint action one-hot has n·A entries).
        hypernet_embed: Hh (64) of the transformation.
        num_kernel: K (4).
        adv_hypernet_layers: 1 (single Linear) or 2 (``Linear -> ReLU -> Linear``) per extractor.
        adv_hypernet_embed: Ha (64).
        is_minus_one, weighted_head, is_adv_attention, is_stop_gradient: the reference's flags; all
            True (the preset). ``is_stop_gradient=False`` lets gradients flow through the advantages.
    """

    def __init__(
        self,
        n_agents: int,
        state_dim: int,
        n_actions: int = 0,
        hypernet_embed: int = 64,
        num_kernel: int = 4,
        adv_hypernet_layers: int = 2,
        adv_hypernet_embed: int = 64,
        is_minus_one: bool = True,
        weighted_head: bool = True,
        is_adv_attention: bool = True,
        is_stop_gradient: bool = True,
    ) -> None:
        super().__init__()
        n, S, A, Hh, Ha = int(n_agents), int(state_dim), int(n_actions), int(hypernet_embed), int(adv_hypernet_embed)
        if A < 1:
            raise ValueError(f"QPLEXMixer: n_actions must be >= 1, got {n_actions!r}")
        if not (is_minus_one and weighted_head and is_adv_attention):
            raise ValueError("QPLEXMixer: only is_minus_one, weighted_head and is_adv_attention = True are implemented (as the preset)")
        if adv_hypernet_layers not in (1, 2):
            raise ValueError(f"QPLEXMixer: adv_hypernet_layers must be 1 or 2, got {adv_hypernet_layers!r}")
        self.n_agents, self.state_dim, self.n_actions, self.num_kernel = n, S, A, int(num_kernel)
        self.stop_gradient = bool(is_stop_gradient)
        self.hyper_w_final = nn.Sequential(nn.Linear(S, Hh), nn.ReLU(), nn.Linear(Hh, n))
        self.V = nn.Sequential(nn.Linear(S, Hh), nn.ReLU(), nn.Linear(Hh, n))

        def extractor(inp: int, out: int) -> nn.Module:
            if adv_hypernet_layers == 1:
                return nn.Linear(inp, out)
            return nn.Sequential(nn.Linear(inp, Ha), nn.ReLU(), nn.Linear(Ha, out))

        K = self.num_kernel
        self.key_extractors = nn.ModuleList(extractor(S, 1) for _ in range(K))
        self.agents_extractors = nn.ModuleList(extractor(S, n) for _ in range(K))
        self.action_extractors = nn.ModuleList(extractor(S + n * A, n) for _ in range(K))

    def transform(self, states: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``(w [M, n] > 0, v [M, n])`` of the per-agent transformation."""
        s = states.reshape(-1, self.state_dim)
        return self.hyper_w_final(s).abs() + 1e-10, self.V(s)

    def lambda_weights(self, states: torch.Tensor, actions_onehot: torch.Tensor) -> torch.Tensor:
        """``λ [M, n] > 0``: the joint-action attention weights of the advantages."""
        s = states.reshape(-1, self.state_dim)
        sa = torch.cat([s, actions_onehot.reshape(-1, self.n_agents * self.n_actions).to(s.dtype)], dim=-1)  # [M, S + n·A]
        lam = torch.zeros(s.shape[0], self.n_agents, dtype=s.dtype, device=s.device)
        for key, agents, action in zip(self.key_extractors, self.agents_extractors, self.action_extractors):
            lam = lam + (key(s).abs() + 1e-10) * torch.sigmoid(agents(s)) * torch.sigmoid(action(sa))  # [M, n]
        return lam

    def forward(
        self,
        qs: torch.Tensor,
        states: torch.Tensor,
        actions_onehot: torch.Tensor | None = None,
        max_qs: torch.Tensor | None = None,
    ) -> torch.Tensor:
        if actions_onehot is None or max_qs is None:
            raise ValueError("QPLEXMixer needs actions_onehot [..., n, A] and max_qs [..., n] (the per-agent greedy values)")
        lead = qs.shape[:-1]
        q = qs.reshape(-1, self.n_agents)  # [M, n]  Q_i(τ^i, u^i)
        s = states.reshape(-1, self.state_dim).to(q.dtype)  # [M, S]
        w, v = self.transform(s)  # [M, n] each
        q_prime = w * q + v  # Q'_i
        v_prime = w * max_qs.reshape(-1, self.n_agents).to(q.dtype) + v  # V'_i
        adv = q_prime - v_prime  # A'_i <= 0 when max_qs is the max
        if self.stop_gradient:
            adv = adv.detach()
        lam = self.lambda_weights(s, actions_onehot)  # [M, n]
        q_tot = q_prime.sum(dim=-1) + ((lam - 1.0) * adv).sum(dim=-1)
        return q_tot.view(lead)


class CentralQMixer(nn.Module):
    """WQMIX's unrestricted central mixer ``Q̂*(s, u)`` (docs/reference/algorithms.md §4.6).

    ``f = Linear(S + n·c, D) -> ReLU -> Linear(D, D) -> ReLU -> Linear(D, D) -> ReLU -> Linear(D, 1)`` on
    ``[s, Q̂_1(u^1), …, Q̂_n(u^n)]`` plus ``V(s) = Linear(S, D) -> ReLU -> Linear(D, 1)``; no constraint.

    Args:
        n_agents, state_dim: n and S.
        central_mixing_embed_dim: D (256).
        central_action_embed: c, values per agent and action from the central agent (1).
    """

    def __init__(self, n_agents: int, state_dim: int, central_mixing_embed_dim: int = 256, central_action_embed: int = 1) -> None:
        super().__init__()
        n, S, D, c = int(n_agents), int(state_dim), int(central_mixing_embed_dim), int(central_action_embed)
        self.n_agents, self.state_dim, self.action_embed = n, S, c
        self.net = nn.Sequential(
            nn.Linear(S + n * c, D), nn.ReLU(), nn.Linear(D, D), nn.ReLU(), nn.Linear(D, D), nn.ReLU(), nn.Linear(D, 1)
        )
        self.V = nn.Sequential(nn.Linear(S, D), nn.ReLU(), nn.Linear(D, 1))

    def forward(self, qs: torch.Tensor, states: torch.Tensor) -> torch.Tensor:
        lead = states.shape[:-1]
        s = states.reshape(-1, self.state_dim).to(qs.dtype)  # [M, S]
        q = qs.reshape(s.shape[0], self.n_agents * self.action_embed)  # [M, n·c]
        return (self.net(torch.cat([s, q], dim=-1)) + self.V(s)).view(lead)


#: mixers by name (policy-based issues add their critics elsewhere)
MIXERS: dict[str, type[nn.Module]] = {
    "vdn": VDNMixer,
    "qmix": QMIXMixer,
    "qmixer": QMixer,
    "qatten": QattenMixer,
    "qplex": QPLEXMixer,
    "central_qmix": CentralQMixer,
}


def build_mixer(name: str | None, n_agents: int, state_dim: int, **kwargs) -> nn.Module | None:
    """Instantiate mixer ``name`` (None: no mixer, as in IQL)."""
    if name is None:
        return None
    if name not in MIXERS:
        raise ValueError(f"unknown mixer {name!r}; known: {sorted(MIXERS)}")
    return MIXERS[name](n_agents, state_dim, **kwargs)
