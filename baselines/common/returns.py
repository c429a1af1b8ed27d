"""Targets over padded episode batches (docs/reference/algorithms.md §3).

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
    """TD(λ) = Peng's Q(λ) returns of docs/reference/algorithms.md §3, per episode (bootstraps at truncation).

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
    # The recursion is affine in G_{t+1}: G_t = a_t + c_t G_{t+1} with
    #   a_t = m_t [r_t + γ ((1 - λ) + λ (1 - m_{t+1})) (1 - d_t) Q̄_{t+1}],  c_t = γ λ m_t m_{t+1};
    # a and c are computed for all t at once, leaving one fused multiply-add per step (time-major, contiguous).
    bootstrap = (1.0 - d) * target_values[:, 1:]
    a = m * (r + gamma * ((1.0 - td_lambda) + td_lambda * (1.0 - m_next)) * bootstrap)
    c = (gamma * td_lambda) * (m * m_next)
    if T == 0:
        return a
    a = a.transpose(0, 1).contiguous()  # [T, B, *extra]
    c = c.transpose(0, 1).expand_as(a).contiguous()
    if torch.is_grad_enabled() and (a.requires_grad or c.requires_grad):  # out= does not record gradients
        g = a[T - 1]
        steps = [g]
        for t in range(T - 2, -1, -1):
            g = torch.addcmul(a[t], c[t], g)
            steps.append(g)
        return torch.stack(steps[::-1], dim=1)
    targets = torch.empty_like(a)
    targets[T - 1] = a[T - 1]  # c_{T-1} = 0: nothing follows the batch's last transition
    for t in range(T - 2, -1, -1):
        torch.addcmul(a[t], c[t], targets[t + 1], out=targets[t])
    return targets.transpose(0, 1).contiguous()


def gae_advantages(
    rewards: torch.Tensor,
    terminated: torch.Tensor,
    mask: torch.Tensor,
    values: torch.Tensor,
    gamma: float,
    gae_lambda: float,
) -> torch.Tensor:
    """Generalised advantage estimates per episode (bootstraps at truncation).

    ``δ_t = r_t + γ (1 - d_t) V_{t+1} - V_t`` and ``A_t = δ_t + γ λ A_{t+1}`` for ``t < L``, with
    ``A_L = 0``; ``A_t = 0`` for ``t >= L``. ``A_t + V_t`` equals the TD(λ) return of
    :func:`td_lambda_targets` with ``Q̄ = V``.

    Args:
        rewards, terminated, mask: ``[B, T]`` as in :func:`td_lambda_targets`.
        values: ``[B, T + 1]`` state values ``V_t`` (``V_L`` is the bootstrap of a truncated episode).
        gamma: discount γ.
        gae_lambda: λ in [0, 1].

    Returns:
        ``[B, T]`` advantages.
    """
    if not 0.0 <= gae_lambda <= 1.0:
        raise ValueError(f"gae_lambda must be in [0, 1], got {gae_lambda}")
    B, T = rewards.shape
    if values.shape != (B, T + 1):
        raise ValueError(f"values must have shape [B={B}, T+1={T + 1}], got {tuple(values.shape)}")
    r, d, m = (x.to(values.dtype) for x in (rewards, terminated, mask))
    deltas = m * (r + gamma * (1.0 - d) * values[:, 1:] - values[:, :-1])  # [B, T]
    advantages = torch.zeros_like(deltas)
    a_next = torch.zeros_like(values[:, 0])
    for t in range(T - 1, -1, -1):
        # past the last transition (m_{t+1} = 0) A_{t+1} = 0, so no mask beyond m_t is needed
        a_next = deltas[:, t] + gamma * gae_lambda * m[:, t] * a_next
        advantages[:, t] = a_next
    return advantages


def tree_backup_targets(
    rewards: torch.Tensor,
    terminated: torch.Tensor,
    mask: torch.Tensor,
    q_taken: torch.Tensor,
    expected_q: torch.Tensor,
    traces: torch.Tensor,
    gamma: float,
    tb_lambda: float,
    n_steps: int,
) -> torch.Tensor:
    """DOP's N-step tree-backup targets (docs/reference/algorithms.md §5.9).

    ``δ_t = m_t (r_t + γ (1 - d_t) E_{t+1} - Q̄_t)`` and
    ``y_t = Q̄_t + Σ_{j=0}^{N-1} (γ λ_tb)^j (Π_{l=1}^{j} c_{t+l}) δ_{t+j}``, terms past the batch or the
    episode being 0 (their ``δ`` is masked); ``y_t = 0`` where ``m_t = 0``.

    Args:
        rewards, terminated, mask: ``[B, T]`` as in :func:`td_lambda_targets`.
        q_taken: ``[B, T + 1]`` target joint values at the taken actions ``Q̄_tot(s_t, u_t)``.
        expected_q: ``[B, T + 1]`` expected target values ``E_t = Mix̄(s_t, [Σ_a π̃_i(a) Q̄_i(a)]_i)``
            (``E_L`` bootstraps a truncated episode; after a terminal ``(1 - d)`` removes it).
        traces: ``[B, T + 1]`` ``c_t = Π_i π̃_i(u_t^i)`` under the current policy.
        gamma: discount γ; tb_lambda: λ_tb; n_steps: N (``step``, ≥ 1).

    Returns:
        ``[B, T]`` targets.
    """
    if n_steps < 1:
        raise ValueError(f"n_steps must be >= 1, got {n_steps}")
    B, T = rewards.shape
    for name, x in (("q_taken", q_taken), ("expected_q", expected_q), ("traces", traces)):
        if x.shape != (B, T + 1):
            raise ValueError(f"{name} must have shape [B={B}, T+1={T + 1}], got {tuple(x.shape)}")
    r, d, m = (x.to(q_taken.dtype) for x in (rewards, terminated, mask))
    deltas = m * (r + gamma * (1.0 - d) * expected_q[:, 1:] - q_taken[:, :-1])  # [B, T]
    targets = q_taken[:, :-1].clone()
    for t in range(T):
        weight = torch.ones_like(targets[:, 0])
        for j in range(min(n_steps, T - t)):
            if j > 0:
                weight = weight * gamma * tb_lambda * traces[:, t + j]
            targets[:, t] = targets[:, t] + weight * deltas[:, t + j]
    return m * targets
