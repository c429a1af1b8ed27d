"""Agent networks, mixers and masked action selection (docs/reference/algorithms.md §2, §4, §12.2, §12.3, §12.5)."""

from __future__ import annotations

import pytest
import torch

from baselines.common.exploration import EpsilonSchedule, epsilon_greedy, masked_argmax
from baselines.networks import MLPAgent, QMIXMixer, RNNAgent, VDNMixer, build_mixer


def n_params(module: torch.nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())


def linear(i: int, o: int) -> int:
    return i * o + o


def test_qmix_mixer_parameter_count_matrix_game():
    n, S, E, Hh = 2, 2, 32, 64
    mixer = QMIXMixer(n, S, mixing_embed_dim=E, hypernet_embed=Hh)
    expected = (
        linear(S, Hh) + linear(Hh, n * E)  # hyper_w1
        + linear(S, E)  # hyper_b1
        + linear(S, Hh) + linear(Hh, E)  # hyper_w2
        + linear(S, E) + linear(E, 1)  # hyper_b2
    )  # fmt: skip
    assert n_params(mixer) == expected == 6849  # 192 + 4160 + 96 + 192 + 2080 + 96 + 33
    assert n_params(VDNMixer(n, S)) == 0


def test_qmix_mixer_layer_shapes():
    mixer = QMIXMixer(3, 5, mixing_embed_dim=8, hypernet_embed=16)
    assert [tuple(p.shape) for p in mixer.hyper_w1.parameters()] == [(16, 5), (16,), (24, 16), (24,)]
    assert tuple(mixer.hyper_b1.weight.shape) == (8, 5)
    assert [tuple(p.shape) for p in mixer.hyper_w2.parameters()] == [(16, 5), (16,), (8, 16), (8,)]
    assert [tuple(p.shape) for p in mixer.hyper_b2.parameters()] == [(8, 5), (8,), (1, 8), (1,)]
    out = mixer(torch.randn(4, 7, 3), torch.randn(4, 7, 5))
    assert out.shape == (4, 7)


def test_rnn_agent_parameter_count():
    inp, H, A = 2 + 3 + 2, 64, 3
    agent = RNNAgent(inp, H, A)
    gru = 3 * H * H + 3 * H * H + 6 * H  # GRUCell: W_ih, W_hh, b_ih, b_hh
    assert n_params(agent) == linear(inp, H) + gru + linear(H, A)


def _partials(mixer, n=3, S=4, samples=256):
    torch.manual_seed(0)
    qs = torch.randn(samples, n, requires_grad=True) * 5
    qs.retain_grad()
    states = torch.randn(samples, S) * 3
    mixer(qs, states).sum().backward()
    return qs.grad


def test_qmix_monotonic_partials_non_negative():
    for positive in ("abs", "softplus", "quadratic"):
        torch.manual_seed(1)
        grad = _partials(QMIXMixer(3, 4, monotonic=True, positive=positive))
        assert torch.all(grad >= 0), positive


def test_qmix_non_monotonic_ablation_has_negative_partials():
    torch.manual_seed(2)
    grad = _partials(QMIXMixer(3, 4, monotonic=False))
    assert (grad < 0).any()


def test_vdn_sums():
    qs = torch.randn(2, 5, 3)
    torch.testing.assert_close(VDNMixer(3, 4)(qs, torch.zeros(2, 5, 4)), qs.sum(-1))
    assert build_mixer(None, 3, 4) is None
    with pytest.raises(ValueError, match="unknown mixer"):
        build_mixer("nope", 3, 4)


@pytest.mark.parametrize("cls", [RNNAgent, MLPAgent])
def test_agent_step_equals_unroll(cls):
    torch.manual_seed(3)
    agent = cls(6, 16, 4, use_layer_norm=True, use_orthogonal=True)
    x = torch.randn(5, 7, 6)
    seq = agent.unroll(x)
    h = agent.init_hidden(5)
    outs = []
    for t in range(7):
        out, h = agent.step(x[:, t], h)
        outs.append(out)
    stepped = torch.stack(outs, dim=1)
    torch.testing.assert_close(stepped, seq, rtol=1e-5, atol=1e-5)
    # training unrolls (gru_sequence's hand-written backward for the GRU) give the step loop's gradients
    g_seq = torch.autograd.grad(seq.square().sum(), list(agent.parameters()))
    g_step = torch.autograd.grad(stepped.square().sum(), list(agent.parameters()))
    for a, b in zip(g_seq, g_step):
        torch.testing.assert_close(a, b, rtol=0, atol=2e-5 * max(1.0, float(b.abs().max())))


def test_orthogonal_output_gain_and_zero_bias():
    agent = RNNAgent(6, 16, 4, use_orthogonal=True, gain=0.01)
    assert torch.all(agent.fc1.bias == 0) and torch.all(agent.fc2.bias == 0)
    assert agent.fc2.weight.abs().max() < 0.02


def test_masked_argmax_and_epsilon_greedy_never_pick_unavailable():
    q = torch.tensor([[10.0, 1.0, 2.0], [0.0, 5.0, 9.0]])
    avail = torch.tensor([[False, True, True], [True, True, False]])
    assert masked_argmax(q, avail).tolist() == [2, 1]
    gen = torch.Generator().manual_seed(0)
    big_q = q.repeat(500, 1)
    big_avail = avail.repeat(500, 1)
    for eps in (0.0, 0.5, 1.0):
        picks = epsilon_greedy(big_q, big_avail, eps, generator=gen)
        assert torch.all(big_avail.gather(1, picks[:, None]))
    uniform = epsilon_greedy(big_q, big_avail, 1.0, generator=gen)
    assert set(uniform[0::2].tolist()) == {1, 2}


def test_epsilon_schedule():
    sched = EpsilonSchedule(1.0, 0.05, 100_000)
    assert sched(0) == 1.0
    assert sched(50_000) == pytest.approx(0.525)
    assert sched(100_000) == pytest.approx(0.05)
    assert sched(10**7) == pytest.approx(0.05)
    assert EpsilonSchedule(1.0, 0.05, 0)(0) == 0.05
