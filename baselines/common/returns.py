"""Targets over padded episode batches (algorithms.md §3).

Shapes: a batch holds ``B`` episodes padded to ``T + 1`` indices; transitions ``t = 0..T-1``.
Episode ``b`` has ``L_b`` transitions, ``mask[b, t] = 1[t < L_b]`` and ``terminated[b, t] = 1``
only at ``t = L_b - 1`` of an episode that terminated (a truncation has no terminal flag).
"""

from __future__ import annotations

import torch


def valid_mask(lengths: torch.Tensor, T: int) -> torch.Tensor:
    """``m [B, T]`` with ``m[b, t] = 1[t < L_b]`` (float)."""
    steps = torch.arange(T, device=lengths.device)
    return (steps[None, :] < lengths[:, None]).float()


def td_lambda_targets(
    rewards: torch.Tensor,
    terminated: torch.Tensor,
    mask: torch.Tensor,
    target_values: torch.Tensor,
    gamma: float,
    td_lambda: float,
) -> torch.Tensor:
    """TD(λ) = Peng's Q(λ) returns of algorithms.md §3, per episode (bootstraps at truncation).

    ``G_L = (1 - d_{L-1}) Q̄_L``, ``G_t = r_t + γ[(1 - λ)(1 - d_t) Q̄_{t+1} + λ G_{t+1}]`` for ``t < L``,
    and ``G_t = 0`` for ``t >= L``.

    Args:
        rewards: ``[B, T]`` team rewards ``r_t``.
        terminated: ``[B, T]`` terminal flags ``d_t`` (1 only at the last transition of a terminated episode).
        mask: ``[B, T]`` valid-transition mask ``m_t``.
        target_values: ``[B, T + 1, *extra]`` target values ``Q̄_t`` (extra trailing dims, e.g. agents
            for IQL, broadcast against the ``[B, T]`` inputs).
        gamma: discount γ.
        td_lambda: λ in [0, 1]; 0 gives the one-step target, 1 the Monte-Carlo return.

    Returns:
        ``[B, T, *extra]`` targets (no gradient flows into them if ``target_values`` is detached).
    """
    if not 0.0 <= td_lambda <= 1.0:
        raise ValueError(f"td_lambda must be in [0, 1], got {td_lambda}")
    B, T = rewards.shape
    if target_values.shape[:2] != (B, T + 1):
        raise ValueError(f"target_values must have shape [B={B}, T+1={T + 1}, ...], got {tuple(target_values.shape)}")
    extra = target_values.dim() - 2
    view = (B, T) + (1,) * extra

    def expand(x: torch.Tensor) -> torch.Tensor:
        return x.reshape(view).to(target_values.dtype)

    r, d, m = expand(rewards), expand(terminated), expand(mask)
    # m_{t+1} = 0 marks t = L - 1: there G_{t+1} is the (masked) bootstrap (1 - d_t) Q̄_{t+1} itself
    m_next = torch.cat([m[:, 1:], torch.zeros_like(m[:, :1])], dim=1)
    targets = torch.zeros((B, T) + tuple(target_values.shape[2:]), dtype=target_values.dtype, device=target_values.device)
    g_next = torch.zeros_like(target_values[:, 0])
    for t in range(T - 1, -1, -1):
        bootstrap = (1.0 - d[:, t]) * target_values[:, t + 1]
        g_follow = m_next[:, t] * g_next + (1.0 - m_next[:, t]) * bootstrap
        g = r[:, t] + gamma * ((1.0 - td_lambda) * bootstrap + td_lambda * g_follow)
        g = m[:, t] * g
        targets[:, t] = g
        g_next = g
    return targets


#: the paper's name for the same targets when ``Q̄`` is the greedy (double-Q) value
peng_q_lambda_targets = td_lambda_targets


def one_step_targets(
    rewards: torch.Tensor, terminated: torch.Tensor, mask: torch.Tensor, target_values: torch.Tensor, gamma: float
) -> torch.Tensor:
    """``y_t = m_t (r_t + γ (1 - d_t) Q̄_{t+1})``, the λ = 0 case (IQL)."""
    return td_lambda_targets(rewards, terminated, mask, target_values, gamma, 0.0)
