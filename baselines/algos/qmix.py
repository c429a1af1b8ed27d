"""QMIX (Rashid et al. 2018) with the finetuned settings of Hu et al. (docs/reference/algorithms.md §5.3).

Hyperparameters (paper defaults = preset ``qmix``): Adam, lr 1e-3, batch 128 of a 5000-episode
buffer, 8 episodes per iteration, TD(λ = 0.6), ε 1 -> 0.05 over 100k steps, GRU 64, mixer
E = 32 / Hh = 64 with ``abs`` weights (``monotonic=False`` is the ablation), target copy every
200 episodes, gradient clip 10, γ = 0.99.
"""

from __future__ import annotations

from typing import Any

import torch

from baselines.common.returns import td_lambda_targets
from baselines.common.value_based import ValueDecompositionAlgorithm


class QMIX(ValueDecompositionAlgorithm):
    """Monotonic value factorisation ``Q_tot = Mix(s, Q_1..Q_n)``, ``∂Q_tot/∂Q_i >= 0``.

    Args:
        mixing_embed_dim: E (32; 64 in ``qmix_large``).
        hypernet_embed: Hh (64; 256 in ``qmix_large``).
        monotonic: keep ``pos(W) = |W|`` on the mixing weights (True); False removes it (ablation).
        positive: ``"abs"`` (default), ``"softplus"`` or ``"quadratic"``.
        (others): see :class:`~baselines.common.value_based.ValueDecompositionAlgorithm`.
    """

    algo_name = "qmix"
    mixer = "qmix"

    def __init__(
        self,
        policy: str | type = "RnnPolicy",
        env: Any = None,
        learning_rate: float | Any = 1e-3,
        *,
        mixing_embed_dim: int = 32,
        hypernet_embed: int = 64,
        monotonic: bool = True,
        positive: str = "abs",
        **kwargs: Any,
    ) -> None:
        kwargs.setdefault(
            "mixer_kwargs", dict(mixing_embed_dim=mixing_embed_dim, hypernet_embed=hypernet_embed, monotonic=monotonic, positive=positive)
        )
        super().__init__(policy, env, learning_rate, **kwargs)

    def train(self) -> None:
        """One gradient step on a batch of whole episodes.

        Computed on the valid transitions only (the loss is the same as over the padded batch,
        where padding is masked to zero): the agents unroll each episode over its ``L_b + 1``
        indices and both mixers run on the rows ``t < L_b`` (online, ``s_t``) and ``t + 1 <= L_b``
        (target, ``s_{t+1}``) gathered into one flat batch.
        """
        policy = self.policy
        batch = self.replay_buffer.sample(self.batch_size)  # B episodes, T + 1 indices
        mask = batch.mask  # [B, T]  m_t = 1[t < L_b]
        B, T = mask.shape

        qs, target_qs = self.agent_q_values(batch)  # [B, T+1, N, A]  online utilities; target utilities (no grad)
        chosen = qs[:, :-1].gather(3, batch.actions[:, :-1].unsqueeze(-1)).squeeze(-1)  # [B, T, N]  Q_i(τ_t, u_t)
        target_agent_qs = self.double_q_targets(batch, qs, target_qs)  # [B, T+1, N]  Q̄_i(τ_t, ū_t)

        valid = mask.reshape(-1).nonzero().squeeze(-1)  # flat (b, t) of the valid transitions, b·T + t
        rows = valid + torch.div(valid, T, rounding_mode="floor")  # the same transitions in [B·(T+1)] rows: b·(T+1) + t
        states = batch.state.reshape(B * (T + 1), -1)
        q_valid = policy.mix(chosen.reshape(B * T, -1).index_select(0, valid), states.index_select(0, rows))  # Q_tot(s_t, u_t)
        with torch.no_grad():
            next_rows = rows + 1
            target_valid = policy.mix(
                target_agent_qs.reshape(B * (T + 1), -1).index_select(0, next_rows), states.index_select(0, next_rows), target=True
            )  # Q̄_{t+1} = Mix̄(s_{t+1}, Q̄_i(τ_{t+1}, ū_{t+1}))
            target_next = mask.new_zeros(B * T).index_copy(0, valid, target_valid).view(B, T)  # [B, T]  Q̄_{t+1}, 0 on padding
            target_tot = torch.cat([mask.new_zeros(B, 1), target_next], dim=1)  # [B, T+1]  Q̄_t (Q̄_0 is never read)
        q_tot = mask.new_zeros(B * T).index_copy(0, valid, q_valid).view(B, T)  # [B, T], 0 on padding
        targets = td_lambda_targets(batch.reward, batch.terminated, mask, target_tot, self.gamma, self.td_lambda)  # [B, T]  G_t

        td_error = (q_tot - targets) * mask
        loss = 0.5 * (td_error**2).sum() / mask.sum()  # ½ Σ m (Q_tot - G)² / Σ m

        grad_norm = self._gradient_step(loss, policy.optimizer, policy.trainable_parameters())
        self.log_train(loss, td_error, mask, q_tot.detach(), targets, grad_norm)
