"""QMIX (Rashid et al. 2018) with the finetuned settings of Hu et al. (algorithms.md §5.3).

Hyperparameters (paper defaults = preset ``qmix``): Adam, lr 1e-3, batch 128 of a 5000-episode
buffer, 8 episodes per iteration, TD(λ = 0.6), ε 1 -> 0.05 over 100k steps, GRU 64, mixer
E = 32 / Hh = 64 with ``abs`` weights (``monotonic=False`` is the ablation), target copy every
200 episodes, gradient clip 10, γ = 0.99.
"""

from __future__ import annotations

from typing import Any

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
        """One gradient step on a batch of whole episodes."""
        policy = self.policy
        batch = self.replay_buffer.sample(self.batch_size)  # B episodes, T + 1 indices
        mask = batch.mask  # [B, T]  m_t = 1[t < L_b]

        qs = policy.unroll(batch.obs, batch.actions)  # [B, T+1, N, A]  online utilities
        chosen = qs[:, :-1].gather(3, batch.actions[:, :-1].unsqueeze(-1)).squeeze(-1)  # [B, T, N]  Q_i(τ_t, u_t)
        q_tot = policy.mix(chosen, batch.state[:, :-1])  # [B, T]

        target_agent_qs = self.double_q_targets(batch, qs)  # [B, T+1, N]  Q̄_i(τ_t, ū_t)
        target_tot = policy.mix(target_agent_qs, batch.state, target=True).detach()  # [B, T+1]  Q̄_t
        targets = td_lambda_targets(batch.reward, batch.terminated, mask, target_tot, self.gamma, self.td_lambda)  # [B, T]  G_t

        td_error = (q_tot - targets) * mask
        loss = 0.5 * (td_error**2).sum() / mask.sum()  # ½ Σ m (Q_tot - G)² / Σ m

        grad_norm = self._gradient_step(loss, policy.optimizer, policy.trainable_parameters())
        self.log_train(loss, td_error, mask, q_tot.detach(), targets, grad_norm)
