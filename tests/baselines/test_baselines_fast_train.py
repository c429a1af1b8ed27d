"""The fast QMIX / VDN gradient step against a straightforward reference computation.

The training step computes only what the loss reads: agents unrolled over each episode's valid
indices (length-aware segments), mixers on the valid rows only with their state layers fused into
one matrix product, TD(λ) as one multiply-add per step, batches gathered with torch. Each piece,
and one whole gradient step, is compared here with the plain formulation written out directly
(full padded unroll, ``bmm`` mixers through the ``nn.Sequential`` hypernetworks, the spec's
recursion of docs/reference/algorithms.md §3 step by step): same loss and gradients up to float rounding.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
import torch
import torch.nn.functional as F

import baselines.networks.agents as agents_module
import depp_envs
from baselines.algos import QMIX, VDN
from baselines.common.buffers import EpisodeData
from baselines.common.exploration import masked_argmax
from baselines.common.returns import td_lambda_targets, valid_mask
from baselines.networks.agents import RNNAgent, plan_segments
from baselines.networks.mixers import QMixer, QMIXMixer


# ------------------------------------------------------------------------------ references (the plain formulation)
def reference_qmix_mixer(mixer: QMIXMixer, qs: torch.Tensor, states: torch.Tensor) -> torch.Tensor:
    """docs/reference/algorithms.md §4.2 through the hypernetwork modules, ``bmm`` for the mixing products."""
    n, E = mixer.n_agents, mixer.embed_dim
    q = qs.reshape(-1, 1, n)
    s = states.reshape(-1, mixer.state_dim)
    w1 = mixer.pos(mixer.hyper_w1(s)).view(-1, n, E)
    b1 = mixer.hyper_b1(s).view(-1, 1, E)
    hidden = F.elu(torch.bmm(q, w1) + b1)
    w2 = mixer.pos(mixer.hyper_w2(s)).view(-1, E, 1)
    b2 = mixer.hyper_b2(s).view(-1, 1, 1)
    return (torch.bmm(hidden, w2) + b2).view(qs.shape[:-1])


def reference_qmixer(mixer: QMixer, qs: torch.Tensor, states: torch.Tensor) -> torch.Tensor:
    """docs/reference/algorithms.md §4.3 through the hypernetwork modules, ``bmm`` for the mixing products."""
    n, E = mixer.n_agents, mixer.embed_dim
    q = qs.reshape(-1, 1, n)
    s = states.reshape(-1, mixer.state_dim)
    w1 = mixer.pos(mixer.hyper_w_1(s)).view(-1, n, E)
    hidden = F.elu(torch.bmm(q, w1) + mixer.hyper_b_1(s).view(-1, 1, E))
    w_final = mixer.pos(mixer.hyper_w_final(s)).view(-1, E, 1)
    return (torch.bmm(hidden, w_final) + mixer.V(s).view(-1, 1, 1)).view(qs.shape[:-1])


def reference_td_lambda(r, d, m, q, gamma, lam):
    """The spec's recursion (§3) step by step, as first written: G_t from g_follow and the bootstrap."""
    B, T = r.shape
    m_next = torch.cat([m[:, 1:], torch.zeros_like(m[:, :1])], dim=1)
    out = torch.zeros(B, T)
    g_next = torch.zeros(B)
    for t in range(T - 1, -1, -1):
        bootstrap = (1 - d[:, t]) * q[:, t + 1]
        g_follow = m_next[:, t] * g_next + (1 - m_next[:, t]) * bootstrap
        g = m[:, t] * (r[:, t] + gamma * ((1 - lam) * bootstrap + lam * g_follow))
        out[:, t] = g
        g_next = g
    return out


def reference_loss(model: QMIX, batch, mixer_fn) -> torch.Tensor:
    """The QMIX loss over the whole padded batch: full unrolls, mixers on every index, masked afterwards."""
    policy = model.policy
    mask = batch.mask
    qs = policy.unroll(batch.obs, batch.actions)  # the full nn.GRU unroll (no lengths)
    chosen = qs[:, :-1].gather(3, batch.actions[:, :-1].unsqueeze(-1)).squeeze(-1)
    q_tot = mixer_fn(policy.mixer, chosen, batch.state[:, :-1])
    with torch.no_grad():
        target_qs = policy.unroll(batch.obs, batch.actions, target=True)
        greedy = masked_argmax(qs.detach(), batch.avail)  # double Q: online argmax over available actions
        target_agent = target_qs.gather(3, greedy.unsqueeze(-1)).squeeze(-1)
        target_tot = mixer_fn(policy.target_mixer, target_agent, batch.state)
        targets = reference_td_lambda(batch.reward, batch.terminated, mask, target_tot, model.gamma, model.td_lambda)
    td_error = (q_tot - targets) * mask
    return 0.5 * (td_error**2).sum() / mask.sum()


# ------------------------------------------------------------------------------ pieces
@pytest.mark.parametrize("kwargs", [{}, {"positive": "softplus"}, {"positive": "quadratic"}, {"monotonic": False}])
def test_fused_qmix_mixer_matches_reference_values_and_gradients(kwargs):
    torch.manual_seed(0)
    mixer = QMIXMixer(3, 7, mixing_embed_dim=5, hypernet_embed=6, **kwargs)
    qs = torch.randn(4, 6, 3, requires_grad=True)
    states = torch.randn(4, 6, 7)
    weights = torch.randn(4, 6)
    ours = mixer(qs, states)
    (ours * weights).sum().backward()
    ours_grads = [p.grad.clone() for p in mixer.parameters()] + [qs.grad.clone()]
    mixer.zero_grad()
    qs.grad = None
    ref = reference_qmix_mixer(mixer, qs, states)
    (ref * weights).sum().backward()
    torch.testing.assert_close(ours, ref, rtol=1e-5, atol=1e-6)
    for got, want in zip(ours_grads, [p.grad for p in mixer.parameters()] + [qs.grad]):
        torch.testing.assert_close(got, want, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("layers", [1, 2])
def test_fused_qmixer_matches_reference_values_and_gradients(layers):
    torch.manual_seed(1)
    mixer = QMixer(2, 5, mixing_embed_dim=4, hypernet_embed=3, hypernet_layers=layers)
    qs = torch.randn(10, 2, requires_grad=True)
    states = torch.randn(10, 5)
    weights = torch.randn(10)
    (mixer(qs, states) * weights).sum().backward()
    ours_grads = [p.grad.clone() for p in mixer.parameters()] + [qs.grad.clone()]
    mixer.zero_grad()
    qs.grad = None
    (reference_qmixer(mixer, qs, states) * weights).sum().backward()
    torch.testing.assert_close(mixer(qs, states), reference_qmixer(mixer, qs, states), rtol=1e-5, atol=1e-6)
    for got, want in zip(ours_grads, [p.grad for p in mixer.parameters()] + [qs.grad]):
        torch.testing.assert_close(got, want, rtol=1e-5, atol=1e-6)


def test_fused_mixers_keep_their_parameter_names():
    # checkpoints written before the fusion load unchanged: the state_dict is that of the separate layers
    assert list(QMIXMixer(2, 4).state_dict()) == [
        f"{layer}.{p}"
        for layer in ("hyper_w1.0", "hyper_w1.2", "hyper_b1", "hyper_w2.0", "hyper_w2.2", "hyper_b2.0", "hyper_b2.2")
        for p in ("weight", "bias")
    ]
    assert list(QMixer(2, 4, hypernet_layers=1).state_dict()) == [
        f"{layer}.{p}" for layer in ("hyper_w_1", "hyper_w_final", "hyper_b_1", "V.0", "V.2") for p in ("weight", "bias")
    ]


@pytest.mark.parametrize("lam", [0.0, 0.6, 1.0])
def test_td_lambda_matches_the_stepwise_recursion(lam):
    torch.manual_seed(2)
    B, T = 7, 9
    lengths = torch.tensor([9, 1, 4, 9, 6, 2, 9])
    m = valid_mask(lengths, T)
    d = torch.zeros(B, T)
    for b, L in enumerate(lengths.tolist()):
        if b % 2:  # odd episodes terminated, even ones truncated (bootstrap at L)
            d[b, L - 1] = 1.0
    r, q = torch.randn(B, T), torch.randn(B, T + 1)
    ref = reference_td_lambda(r, d, m, q, 0.95, lam)
    torch.testing.assert_close(td_lambda_targets(r, d, m, q, 0.95, lam), ref, rtol=1e-5, atol=1e-6)
    # with gradients enabled on the values the (out-of-place) path gives the same targets and d G_0 / d Q̄_1
    q_grad = q.clone().requires_grad_(True)
    g = td_lambda_targets(r, d, m, q_grad, 0.95, lam)
    torch.testing.assert_close(g.detach(), ref, rtol=1e-5, atol=1e-6)
    g[0, 0].backward()
    # G_0 = r_0 + γ[(1-λ) Q̄_1 + λ G_1] and G_1 depends on Q̄_1 only through t >= 1: ∂G_0/∂Q̄_1 = γ(1-λ)
    assert q_grad.grad[0, 1].item() == pytest.approx(0.95 * (1 - lam), abs=1e-6)


def test_plan_segments_hand_cases():
    lengths = np.array([5, 5, 2, 2])  # sorted, decreasing
    # free segments: unroll [0, 2) for all 4 rows, then [2, 5) for the 2 long rows (4·2 + 2·3 = 14 row-steps)
    assert plan_segments(lengths, 5, overhead=0.0) == [(0, 2, 4), (2, 5, 2)]
    # a segment costing more than the 6 row-steps it saves: one padded unroll
    assert plan_segments(lengths, 5, overhead=10.0) == [(0, 5, 4)]
    assert plan_segments(np.array([3, 3]), 3) == [(0, 3, 2)]
    assert plan_segments(np.array([6, 4, 1]), 6, overhead=0.0) == [(0, 1, 3), (1, 4, 2), (4, 6, 1)]


@pytest.mark.parametrize("layer_norm", [False, True])
@pytest.mark.parametrize("presorted", [False, True], ids=["mixed-order", "longest-first"])
def test_length_aware_unroll_matches_full_unroll_on_valid_indices(layer_norm, presorted, monkeypatch):
    torch.manual_seed(3)
    agent = RNNAgent(5, hidden_size=8, n_outputs=4, use_layer_norm=layer_norm)
    lengths = torch.tensor([3, 12, 1, 7, 12, 5, 2, 9])
    if presorted:  # as replay batches come: rows used in place, no reordering
        lengths = lengths.sort(descending=True).values
    x = torch.randn(8, 12, 5)
    valid = (torch.arange(12)[None, :] < lengths[:, None]).unsqueeze(-1).float()
    weights = torch.randn(8, 12, 4) * valid  # a loss that reads only valid indices
    full = agent.unroll(x)
    (full * weights).sum().backward()
    full_grads = [p.grad.clone() for p in agent.parameters()]
    agent.zero_grad()
    monkeypatch.setattr(agents_module, "SEGMENT_OVERHEAD_ROW_STEPS", 0.0)  # several segments on this tiny batch
    assert len(plan_segments(np.sort(lengths.numpy())[::-1], 12)) > 2
    ours = agent.unroll(x, lengths)
    (ours * weights).sum().backward()
    torch.testing.assert_close(ours * valid, full * valid, rtol=1e-5, atol=1e-6)
    for got, want in zip([p.grad for p in agent.parameters()], full_grads):
        torch.testing.assert_close(got, want, rtol=1e-5, atol=1e-6)
    with pytest.raises(ValueError, match="lengths"):
        agent.unroll(x, torch.tensor([0, 1, 2, 3, 4, 5, 6, 7]))


# ------------------------------------------------------------------------------ one whole gradient step
def _model_with_varied_episodes(cls, seed: int = 0, policy: str = "RnnPolicy"):
    env = depp_envs.make_batched("depp/DiscretePP-v0", 2, n_agents=2, episode_limit=12)
    model = cls(policy, env=env, n_envs=2, batch_size=6, buffer_size=8, hidden_size=16, seed=seed)
    N, O, S, A, T = model.n_agents, model.obs_dim, model.state_dim, model.n_actions, 12
    rng = np.random.default_rng(seed)
    E = 8
    lengths = np.array([12, 3, 7, 1, 12, 5, 9, 2])
    terminated = np.array([False, True, True, False, False, True, False, True])  # truncated short episodes too
    obs = rng.integers(0, 2, (E, T + 1, N, O)).astype(np.float32)
    state = rng.integers(0, 2, (E, T + 1, S)).astype(np.float32)
    avail = rng.random((E, T + 1, N, A)) < 0.6
    avail[..., 0] = True  # every agent has an available action
    actions = rng.integers(0, A, (E, T + 1, N))
    reward = rng.standard_normal((E, T))
    for k, L in enumerate(lengths):  # padding beyond L is zero, as the collector leaves it
        obs[k, L + 1 :] = state[k, L + 1 :] = 0
        avail[k, L + 1 :] = False
        actions[k, L + 1 :] = 0
        reward[k, L:] = 0
    model.replay_buffer.add(EpisodeData(obs, state, avail, actions, reward, lengths, terminated, ~terminated))
    model.learn(1)  # logger
    model.policy.set_training_mode(True)
    with torch.no_grad():  # a target network different from the online one
        gen = torch.Generator().manual_seed(seed)
        for p in list(model.policy.target_agent.parameters()) + list(model.policy.target_mixer.parameters()):
            p.add_(0.3 * torch.randn(p.shape, generator=gen))
    return model


@pytest.mark.parametrize("overhead", [0.0, None])  # several unroll segments; the default (one padded unroll here)
@pytest.mark.parametrize(
    ("cls", "policy", "mixer_fn"),
    [
        (QMIX, "RnnPolicy", reference_qmix_mixer),
        (VDN, "RnnPolicy", lambda mixer, qs, states: qs.sum(-1)),
        (QMIX, "MlpPolicy", reference_qmix_mixer),  # the feed-forward agent ignores lengths
    ],
)
def test_gradient_step_matches_reference_loss_and_gradients(cls, policy, mixer_fn, overhead, monkeypatch):
    if overhead is not None:
        monkeypatch.setattr(agents_module, "SEGMENT_OVERHEAD_ROW_STEPS", overhead)
    model = _model_with_varied_episodes(cls, policy=policy)
    batch = model.replay_buffer.sample(6)
    assert 0 < float(batch.mask.mean()) < 1 and bool(batch.terminated.any()) and bool((batch.lengths < batch.max_t).any())
    row_lengths = np.sort((batch.lengths + 1).clamp(max=batch.max_t + 1).repeat_interleave(2).numpy())[::-1]
    assert (len(plan_segments(row_lengths, batch.max_t + 1)) > 1) == (overhead is not None)
    reference = copy.deepcopy(model)
    ref_loss = reference_loss(reference, batch, mixer_fn)
    ref_params = reference.policy.trainable_parameters()
    ref_grads = torch.autograd.grad(ref_loss, ref_params)

    captured = {}

    def capture(loss, optimizer, params):
        grads = torch.autograd.grad(loss, params)
        captured.update(loss=loss.detach(), grads=grads)
        return 0.0

    model.replay_buffer.sample = lambda k: batch
    model._gradient_step = capture
    model.train()
    torch.testing.assert_close(captured["loss"], ref_loss.detach(), rtol=1e-5, atol=1e-6)
    assert len(captured["grads"]) == len(ref_grads)
    for got, want in zip(captured["grads"], ref_grads):  # float32 rounding of differently ordered sums
        torch.testing.assert_close(got, want, rtol=1e-4, atol=1e-5 * float(want.abs().max()))
    assert model.logger.name_to_value["train/loss"] == pytest.approx(float(ref_loss.detach()), rel=1e-5)


# ------------------------------------------------------------------------------ the shared step, every mixing algorithm
def padded_mixing_loss(model, batch) -> torch.Tensor:
    """The loss of the mixing algorithms over the whole padded batch (full unrolls, mixers on every index)."""
    policy = model.policy
    mask = batch.mask
    qs = policy.unroll(batch.obs, batch.actions)
    q_tot = model.joint_q_values(qs[:, :-1], batch.actions[:, :-1], batch.state[:, :-1], batch.obs[:, :-1], batch.avail[:, :-1])
    with torch.no_grad():
        target_qs = policy.unroll(batch.obs, batch.actions, target=True)
        greedy = masked_argmax(qs.detach(), batch.avail)
        target_tot = model.joint_q_values(target_qs, greedy, batch.state, batch.obs, batch.avail, target=True)
        targets = reference_td_lambda(batch.reward, batch.terminated, mask, target_tot, model.gamma, model.td_lambda)
    td_error = (q_tot - targets) * mask
    return 0.5 * (td_error**2).sum() / mask.sum()


def padded_wqmix_loss(model, batch) -> torch.Tensor:
    """WQMIX's two losses over the whole padded batch (docs/reference/algorithms.md §5.6)."""
    from baselines.algos.wqmix import wqmix_weights

    policy, mask, taken = model.policy, batch.mask, batch.actions
    qs = policy.unroll(batch.obs, taken)
    chosen = qs[:, :-1].gather(3, taken[:, :-1].unsqueeze(-1)).squeeze(-1)
    q_tot = policy.mix(chosen, batch.state[:, :-1])
    greedy = masked_argmax(qs.detach(), batch.avail)
    central_qs = policy.central_unroll(batch.obs, taken)
    central_q = policy.central_mix(central_qs[:, :-1].gather(3, taken[:, :-1].unsqueeze(-1)).squeeze(-1), batch.state[:, :-1])
    with torch.no_grad():
        target_central = policy.central_unroll(batch.obs, taken, target=True).gather(3, greedy.unsqueeze(-1)).squeeze(-1)
        target_tot = policy.central_mix(target_central, batch.state, target=True)
        targets = reference_td_lambda(batch.reward, batch.terminated, mask, target_tot, model.gamma, model.td_lambda)
    weights = wqmix_weights(model.weighting, model.w, q_tot, targets, taken[:, :-1], greedy[:, :-1], target_tot[:, :-1])
    qmix_loss = (weights * ((q_tot - targets) * mask) ** 2).sum() / mask.sum()
    central_loss = 0.5 * (((central_q - targets) * mask) ** 2).sum() / mask.sum()
    return model.qmix_loss * qmix_loss + model.central_loss * central_loss


@pytest.mark.parametrize("name", ["Qatten", "QPLEX", "OWQMIX", "CWQMIX", "VDN", "QMIX"])
def test_the_shared_step_equals_the_padded_computation(name):
    import baselines

    model = _model_with_varied_episodes(getattr(baselines, name))
    batch = model.replay_buffer.sample(6)
    assert 0 < float(batch.mask.mean()) < 1  # padding present: the valid-row path differs from the padded one
    reference = copy.deepcopy(model)
    ref_loss = (padded_wqmix_loss if name.endswith("WQMIX") else padded_mixing_loss)(reference, batch)
    ref_grads = torch.autograd.grad(ref_loss, reference.policy.trainable_parameters(), allow_unused=True)
    captured = {}

    def capture(loss, optimizer, params):
        captured.update(loss=loss.detach(), grads=torch.autograd.grad(loss, params, allow_unused=True))
        return 0.0

    model.replay_buffer.sample = lambda k: batch
    model._gradient_step = capture
    model.train()
    torch.testing.assert_close(captured["loss"], ref_loss.detach(), rtol=1e-5, atol=1e-6)
    for got, want in zip(captured["grads"], ref_grads):
        if want is None:
            assert got is None or not got.abs().any()
            continue
        torch.testing.assert_close(got, want, rtol=1e-4, atol=1e-5 * float(want.abs().max()) + 1e-8)
