"""Qatten, QPLEX and WQMIX networks: layer shapes, closed-form parameter counts, invariants (docs/reference/algorithms.md §4.3-4.6, §12)."""

from __future__ import annotations

import itertools

import pytest
import torch

from baselines.algos.wqmix import wqmix_weights
from baselines.networks import CentralQMixer, QattenMixer, QMixer, QPLEXMixer, RNNAgent, build_mixer

# the matrix game's sizes (§12.5): n = 2 agents, A = 3 actions, S = 2 state entries, O = 2 obs entries
N, A, S, O = 2, 3, 2, 2


def n_params(module: torch.nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())


def linear(i: int, o: int) -> int:
    return i * o + o


def mlp(*sizes: int) -> int:
    return sum(linear(i, o) for i, o in zip(sizes[:-1], sizes[1:]))


# ------------------------------------------------------------------------------ parameter counts


def test_qmixer_original_layout_parameter_counts():
    E, Hh = 32, 64
    two = mlp(S, Hh, E * N) + mlp(S, Hh, E) + linear(S, E) + mlp(S, E, 1)  # hyper_w_1, hyper_w_final, hyper_b_1, V
    one = linear(S, E * N) + linear(S, E) + linear(S, E) + mlp(S, E, 1)
    assert n_params(QMixer(N, S, E, Hh, hypernet_layers=2)) == two == 6849
    assert n_params(QMixer(N, S, E, Hh, hypernet_layers=1)) == one == 513
    with pytest.raises(ValueError, match="hypernet_layers"):
        QMixer(N, S, hypernet_layers=3)


def test_qatten_parameter_count_and_shapes():
    heads, q1, q2, w1, c = 4, 64, 32, 64, 32
    expected = (
        heads * (mlp(S, q1, q2) + linear(O, q2))  # per head: query S -> 64 -> 32, key d_e -> 32
        + mlp(S, w1, heads)  # head weights S -> 64 -> 4
        + mlp(S, c, 1)  # constant S -> 32 -> 1
    )  # fmt: skip
    mixer = QattenMixer(N, S, key_input_dim=O)
    assert n_params(mixer) == expected == 10053
    assert [tuple(p.shape) for p in mixer.query[0].parameters()] == [(64, S), (64,), (32, 64), (32,)]
    assert tuple(mixer.key[0].weight.shape) == (32, O)
    out = mixer(torch.randn(4, 5, N), torch.randn(4, 5, S), agent_features=torch.randn(4, 5, N, O))
    assert out.shape == (4, 5)
    with pytest.raises(ValueError, match="agent_features"):
        mixer(torch.randn(4, N), torch.randn(4, S))
    with pytest.raises(ValueError, match="must equal n_query_embedding_layer2"):
        QattenMixer(N, S, key_input_dim=O, n_key_embedding_layer1=16)


def test_qplex_parameter_count_and_shapes():
    Hh, Ha, K = 64, 64, 4
    expected = (
        mlp(S, Hh, N) + mlp(S, Hh, N)  # w_i(s), v_i(s)
        + K * (mlp(S, Ha, 1) + mlp(S, Ha, N) + mlp(S + N * A, Ha, N))  # key_k, ag_k, ac_k
    )  # fmt: skip
    mixer = QPLEXMixer(N, S, n_actions=A)
    assert n_params(mixer) == expected == 5784
    assert tuple(mixer.action_extractors[0][0].weight.shape) == (Ha, S + N * A)
    one_layer = K * (linear(S, 1) + linear(S, N) + linear(S + N * A, N)) + mlp(S, Hh, N) * 2
    assert n_params(QPLEXMixer(N, S, n_actions=A, adv_hypernet_layers=1)) == one_layer
    out = mixer(torch.randn(7, N), torch.randn(7, S), actions_onehot=torch.zeros(7, N, A), max_qs=torch.randn(7, N))
    assert out.shape == (7,)


def test_wqmix_central_mixer_and_agent_parameter_counts():
    D = 256
    expected = mlp(S + N, D, D, D, 1) + mlp(S, D, 1)  # f on [s, Q̂_1..Q̂_n] plus V(s)
    assert n_params(CentralQMixer(N, S, D, 1)) == expected == 134_146
    inp, H = O + A + N, 64  # obs, last action, agent id
    gru = 2 * 3 * H * H + 2 * 3 * H
    assert n_params(RNNAgent(inp, H, A)) == linear(inp, H) + gru + linear(H, A)
    out = CentralQMixer(N, S)(torch.randn(3, 4, N), torch.randn(3, 4, S))
    assert out.shape == (3, 4)


def test_registry_builds_the_new_mixers():
    assert isinstance(build_mixer("qmixer", N, S), QMixer)
    assert isinstance(build_mixer("qatten", N, S, key_input_dim=O), QattenMixer)
    assert isinstance(build_mixer("qplex", N, S, n_actions=A), QPLEXMixer)
    assert isinstance(build_mixer("central_qmix", N, S), CentralQMixer)


# ------------------------------------------------------------------------------ invariants


def _random_inputs(samples=256, n=3, s=4, d=5, seed=0):
    gen = torch.Generator().manual_seed(seed)
    return (
        torch.randn(samples, n, generator=gen) * 5,
        torch.randn(samples, s, generator=gen) * 3,
        torch.randn(samples, n, d, generator=gen) * 2,
    )


def test_qatten_weights_non_negative_and_monotonic():
    torch.manual_seed(0)
    mixer = QattenMixer(3, 4, key_input_dim=5)
    qs, states, feats = _random_inputs()
    assert torch.all(mixer.head_weight(states) >= 0)
    lam = mixer.attention(states, feats)
    assert torch.all(lam >= 0)
    torch.testing.assert_close(lam.sum(-1), torch.ones(256, 4))
    qs.requires_grad_(True)
    mixer(qs, states, agent_features=feats).sum().backward()
    assert torch.all(qs.grad >= 0)  # ∂Q_tot/∂Q_i = Σ_h w_h λ_{h,i} >= 0


def test_qatten_ablation_has_negative_head_weights_and_partials():
    torch.manual_seed(1)
    mixer = QattenMixer(3, 4, key_input_dim=5, monotonic=False)
    qs, states, feats = _random_inputs(seed=1)
    assert (mixer.head_weight(states) < 0).any()
    qs.requires_grad_(True)
    mixer(qs, states, agent_features=feats).sum().backward()
    assert (qs.grad < 0).any()


def test_qplex_advantage_partials_non_negative():
    torch.manual_seed(2)
    n, s, a, M = 3, 4, 5, 256
    gen = torch.Generator().manual_seed(2)
    states = torch.randn(M, s, generator=gen) * 3
    actions = torch.randint(0, a, (M, n), generator=gen)
    onehot = torch.nn.functional.one_hot(actions, a).float()
    max_qs = torch.randn(M, n, generator=gen)
    adv = -torch.rand(M, n, generator=gen) * 4  # individual advantages A_i = Q_i - max Q_i <= 0
    adv.requires_grad_(True)
    mixer = QPLEXMixer(n, s, n_actions=a, is_stop_gradient=False)
    w, v = mixer.transform(states)
    q_tot = mixer(max_qs + adv, states, actions_onehot=onehot, max_qs=max_qs)
    a_tot = q_tot - (w * max_qs + v).sum(-1)  # A_tot = Q_tot - Σ V'_i
    a_tot.sum().backward()
    assert torch.all(adv.grad >= 0)  # ∂A_tot/∂A_i = λ_i w_i >= 0
    lam = mixer.lambda_weights(states, onehot)
    assert torch.all(lam > 0) and torch.all(w > 0)
    torch.testing.assert_close(adv.grad, (lam * w).detach())
    # the stop-gradient flag changes gradients only, never the value
    mixer.stop_gradient = True
    torch.testing.assert_close(mixer(max_qs + adv, states, actions_onehot=onehot, max_qs=max_qs), q_tot)


def test_qplex_igm_greedy_joint_action_maximises_q_tot():
    torch.manual_seed(3)
    mixer = QPLEXMixer(N, S, n_actions=A)
    gen = torch.Generator().manual_seed(3)
    for _ in range(64):
        utilities = torch.randn(N, A, generator=gen) * 5
        state = torch.randn(1, S, generator=gen) * 3
        max_qs = utilities.max(-1).values
        joints = torch.tensor(list(itertools.product(range(A), repeat=N)))  # [A^N, N]
        chosen = utilities.gather(1, joints.T).T  # [A^N, N]
        onehot = torch.nn.functional.one_hot(joints, A).float()
        q_tot = mixer(chosen, state.expand(len(joints), -1), actions_onehot=onehot, max_qs=max_qs.expand(len(joints), -1))
        greedy = torch.tensor([int(torch.argmax(utilities[i])) for i in range(N)])
        g = int(((joints == greedy).all(-1)).nonzero()[0])
        assert torch.all(q_tot[g] >= q_tot - 1e-5)


def test_qmixer_monotonic_partials_and_ablation():
    qs, states, _ = _random_inputs(seed=4)
    torch.manual_seed(4)
    for monotonic, check in ((True, lambda g: torch.all(g >= 0)), (False, lambda g: (g < 0).any())):
        mixer = QMixer(3, 4, monotonic=monotonic)
        q = qs.clone().requires_grad_(True)
        mixer(q, states).sum().backward()
        assert check(q.grad)


def test_wqmix_optimistic_weights_on_constructed_inputs():
    q_tot = torch.tensor([[1.0, 2.0, 3.0], [0.0, -1.0, 5.0]])
    targets = torch.tensor([[2.0, 2.0, 1.0], [0.5, -2.0, 5.5]])
    w = wqmix_weights("optimistic", 0.1, q_tot, targets)
    expected = torch.tensor([[1.0, 0.1, 0.1], [1.0, 0.1, 1.0]])  # 1 exactly where Q_tot < y (ties get α)
    torch.testing.assert_close(w, expected)


def test_wqmix_central_weights_on_constructed_inputs():
    q_tot = torch.zeros(1, 4)
    targets = torch.tensor([[1.0, 1.0, 3.0, 2.0]])
    greedy_central = torch.tensor([[2.0, 2.0, 2.0, 2.0]])  # Q̂*_target(s_t, ū_t)
    actions = torch.tensor([[[0, 1], [0, 2], [1, 1], [2, 2]]])
    greedy = torch.tensor([[[0, 1], [0, 1], [0, 1], [0, 1]]])
    w = wqmix_weights("central", 0.1, q_tot, targets, actions, greedy, greedy_central)
    # t0 greedy joint action -> 1; t1 one agent off-greedy and y < Q̂* -> α; t2 y > Q̂* -> 1; t3 y == Q̂* -> α
    torch.testing.assert_close(w, torch.tensor([[1.0, 0.1, 1.0, 0.1]]))
    with pytest.raises(ValueError, match="central weighting needs"):
        wqmix_weights("central", 0.1, q_tot, targets)
    with pytest.raises(ValueError, match="weighting must be one of"):
        wqmix_weights("pessimistic", 0.1, q_tot, targets)
