"""TD(λ) / Peng's Q(λ) targets against hand-computed λ-returns (docs/reference/algorithms.md §3, §12.1)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from baselines.common.returns import td_lambda_targets, valid_mask

GAMMA = 0.9
REWARDS = [1.0, 2.0, 3.0, 4.0]
QBAR = [0.5, 1.0, 1.5, 2.0, 2.5]  # target values Q̄_0..Q̄_4 of a 4-step episode

# Hand computations (γ = 0.9), truncated at L = 4 (d = 0, bootstrap on Q̄_4 = 2.5):
#   λ = 0:   G_t = r_t + γ Q̄_{t+1}: 1 + .9*1.0, 2 + .9*1.5, 3 + .9*2.0, 4 + .9*2.5
#   λ = 1:   G_3 = 4 + .9*2.5 = 6.25, G_2 = 3 + .9*6.25 = 8.625, G_1 = 2 + .9*8.625 = 9.7625, G_0 = 1 + .9*9.7625 = 9.78625
#   λ = 0.6: G_3 = 4 + .9*(.4*2.5 + .6*2.5) = 6.25
#            G_2 = 3 + .9*(.4*2.0 + .6*6.25) = 3 + .9*4.55 = 7.095
#            G_1 = 2 + .9*(.4*1.5 + .6*7.095) = 2 + .9*4.857 = 6.3713
#            G_0 = 1 + .9*(.4*1.0 + .6*6.3713) = 1 + .9*4.22278 = 4.800502
TRUNCATED = {
    0.0: [1.9, 3.35, 4.8, 6.25],
    1.0: [9.78625, 9.7625, 8.625, 6.25],
    0.6: [4.800502, 6.3713, 7.095, 6.25],
}
# Terminated at L = 4 (d_3 = 1, no bootstrap):
#   λ = 0:   1.9, 3.35, 4.8, 4
#   λ = 1:   G_3 = 4, G_2 = 3 + 3.6 = 6.6, G_1 = 2 + .9*6.6 = 7.94, G_0 = 1 + .9*7.94 = 8.146
#   λ = 0.6: G_3 = 4, G_2 = 3 + .9*(.8 + .6*4) = 5.88, G_1 = 2 + .9*(.6 + .6*5.88) = 5.7152,
#            G_0 = 1 + .9*(.4 + .6*5.7152) = 4.446208
TERMINATED = {
    0.0: [1.9, 3.35, 4.8, 4.0],
    1.0: [8.146, 7.94, 6.6, 4.0],
    0.6: [4.446208, 5.7152, 5.88, 4.0],
}


def _batch(T: int = 4, pad_value: float = 0.0):
    """Two 4-step episodes (truncated, terminated) padded to T transitions."""
    r = torch.full((2, T), pad_value)
    q = torch.full((2, T + 1), pad_value)
    r[:, :4] = torch.tensor(REWARDS)
    q[:, :5] = torch.tensor(QBAR)
    d = torch.zeros(2, T)
    d[1, 3] = 1.0
    m = valid_mask(torch.tensor([4, 4]), T)
    return r, d, m, q


@pytest.mark.parametrize("lam", [0.0, 0.6, 1.0])
def test_hand_computed_lambda_returns(lam):
    r, d, m, q = _batch()
    g = td_lambda_targets(r, d, m, q, GAMMA, lam)
    np.testing.assert_allclose(g[0].numpy(), TRUNCATED[lam], rtol=1e-6)
    np.testing.assert_allclose(g[1].numpy(), TERMINATED[lam], rtol=1e-6)


@pytest.mark.parametrize("lam", [0.0, 0.6, 1.0])
def test_short_episode_in_longer_batch_keeps_bootstrap_and_zero_padding(lam):
    # the same episodes padded to T = 7 with garbage beyond L: identical targets, zeros on padding
    r, d, m, q = _batch(T=7, pad_value=123.0)
    g = td_lambda_targets(r, d, m, q, GAMMA, lam)
    np.testing.assert_allclose(g[0, :4].numpy(), TRUNCATED[lam], rtol=1e-6)
    np.testing.assert_allclose(g[1, :4].numpy(), TERMINATED[lam], rtol=1e-6)
    assert torch.all(g[:, 4:] == 0)


def test_lambda_zero_is_one_step_and_lambda_one_is_discounted_return():
    torch.manual_seed(0)
    B, T = 5, 6
    r = torch.randn(B, T)
    q = torch.randn(B, T + 1)
    lengths = torch.tensor([6, 3, 1, 6, 4])
    m = valid_mask(lengths, T)
    d = torch.zeros(B, T)
    d[1, 2] = 1.0  # episode 1 terminated; the others truncated
    g0 = td_lambda_targets(r, d, m, q, GAMMA, 0.0)
    expected0 = m * (r + GAMMA * (1 - d) * q[:, 1:])
    torch.testing.assert_close(g0, expected0)
    g1 = td_lambda_targets(r, d, m, q, GAMMA, 1.0)
    for b in range(B):
        L = int(lengths[b])
        tail = 0.0 if d[b, L - 1] else float(q[b, L])
        for t in range(L - 1, -1, -1):
            tail = float(r[b, t]) + GAMMA * tail
            assert g1[b, t].item() == pytest.approx(tail, rel=1e-5, abs=1e-5)


def _reference_recursion(r, d, m, q, gamma, lam):
    """The reference's build_td_lambda_targets, written from the spec's description (§3)."""
    B, T = r.shape
    ret = torch.zeros(B, T + 1)
    ret[:, -1] = q[:, -1] * (1 - d.sum(dim=1))
    for t in range(T - 1, -1, -1):
        ret[:, t] = lam * gamma * ret[:, t + 1] + m[:, t] * (r[:, t] + (1 - lam) * gamma * q[:, t + 1] * (1 - d[:, t]))
    return ret[:, :-1]


@pytest.mark.parametrize("lam", [0.0, 0.3, 0.6, 1.0])
def test_matches_reference_when_episodes_fill_the_batch_or_terminate(lam):
    torch.manual_seed(1)
    B, T = 6, 5
    r = torch.randn(B, T)
    q = torch.randn(B, T + 1)
    lengths = torch.tensor([5, 5, 2, 3, 5, 1])
    m = valid_mask(lengths, T)
    d = torch.zeros(B, T)
    for b, L in enumerate(lengths.tolist()):
        if L < T or b == 1:  # short episodes terminated; full-length ones truncated (except b = 1)
            d[b, L - 1] = 1.0
    ours = td_lambda_targets(r, d, m, q, GAMMA, lam)
    ref = _reference_recursion(r, d, m, q, GAMMA, lam)
    torch.testing.assert_close(ours * m, ref * m, rtol=1e-5, atol=1e-5)


def test_extra_agent_dimension_broadcasts():
    r, d, m, q = _batch()
    q3 = torch.stack([q, 2 * q], dim=-1)  # [B, T+1, 2]
    g = td_lambda_targets(r, d, m, q3, GAMMA, 0.0)
    assert g.shape == (2, 4, 2)
    np.testing.assert_allclose(g[0, :, 0].numpy(), TRUNCATED[0.0], rtol=1e-6)
    assert g[0, 0, 1].item() == pytest.approx(1 + 0.9 * 2.0)


def test_bad_lambda_and_shapes():
    r, d, m, q = _batch()
    with pytest.raises(ValueError, match="td_lambda"):
        td_lambda_targets(r, d, m, q, GAMMA, 1.5)
    with pytest.raises(ValueError, match="T\\+1"):
        td_lambda_targets(r, d, m, q[:, :-1], GAMMA, 0.5)
