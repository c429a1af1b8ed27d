"""Independent Q-learning with recurrent agents and double-Q (docs/reference/algorithms.md §5.1).

Each agent's utility is regressed on the team reward with one-step targets; the values (preset
``iql``) are listed by ``depp options iql``.
"""

from __future__ import annotations

from baselines.common.returns import td_lambda_targets
from baselines.common.value_based import ValueDecompositionAlgorithm


class IQL(ValueDecompositionAlgorithm):
    """Each agent's utility ``Q_i(τ^i, u^i)`` (shared network) regressed on the team reward."""

    algo_name = "iql"
    mixer = None
    option_defaults = {"learning_rate": 5e-4, "batch_size": 32, "td_lambda": 0.0}

    def train(self) -> None:
        """One gradient step; the per-agent loss is averaged over valid agent-steps."""
        policy = self.policy
        batch = self.replay_buffer.sample(self.batch_size)
        mask = batch.mask  # [B, T]
        n = self.n_agents

        qs = policy.unroll(batch.obs, batch.actions)  # [B, T+1, N, A]
        chosen = qs[:, :-1].gather(3, batch.actions[:, :-1].unsqueeze(-1)).squeeze(-1)  # [B, T, N]

        target_qs = self.double_q_targets(batch, qs)  # [B, T+1, N]  Q̄_i(τ_{t}, ū_{t})
        targets = td_lambda_targets(batch.reward, batch.terminated, mask, target_qs, self.gamma, self.td_lambda)  # [B, T, N]  y_t^i

        agent_mask = mask.unsqueeze(-1).expand_as(chosen)  # [B, T, N]
        td_error = (chosen - targets) * agent_mask
        loss = 0.5 * (td_error**2).sum() / (n * mask.sum())  # ½ Σ m (Q_i - y^i)² / (n Σ m)

        grad_norm = self._gradient_step(loss, policy.optimizer, policy.trainable_parameters())
        self.log_train(loss, td_error, agent_mask, chosen.detach(), targets, grad_norm)
