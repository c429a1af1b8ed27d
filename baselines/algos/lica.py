"""LICA (Zhou et al. 2020) with the settings of Hu et al. (docs/reference/algorithms.md §4.7, §5.8, §5.11).

A non-monotonic policy-mixing critic ``Q(s, p_1..p_n)`` (hypernetworks on the state over the
concatenated action vectors) learns SARSA-style TD(λ) targets of the target critic at the stored
actions (loss without ½) on a uniform batch of the on-policy ring; the actors maximise
``Q(s, π_1..π_n)`` end-to-end plus an adaptive entropy term (``entropy_coef``). The critic's target
is hard-copied every ``target_update_interval`` **critic updates** (one per training call). The
values (the paper's, preset ``lica``) are listed by ``depp options lica``.
"""

from __future__ import annotations

from typing import Any

from baselines.common.actor_critic import MultiAgentActorCriticAlgorithm
from baselines.common.exploration import adaptive_entropy_loss, categorical_entropy
from baselines.common.options import TARGET_UPDATE_INTERVAL, integer


class LICA(MultiAgentActorCriticAlgorithm):
    """Policy-mixing critic ``Q(s, π_1..π_n)``; actors are trained end-to-end through it, plus adaptive entropy.

    Options: the actor-critic ones with LICA's defaults (``target_update_interval`` counts critic
    updates) and the critic's below; ``depp options lica`` lists them all, and the reference's key
    names are accepted as aliases.
    """

    algo_name = "lica"
    critic = "lica"
    action_selector = "categorical"
    options = (
        TARGET_UPDATE_INTERVAL.but(meaning="critic updates (one per training call) between hard target copies"),
        integer("lica_mixing_embed_dim", 64, "the critic's mixing width E_L", low=1),
        integer("hypernet_embed_dim", 64, "the critic's hypernetwork width Hl", low=1),
    )
    option_defaults = {
        "learning_rate": 2.5e-3, "critic_lr": 5e-4, "buffer_size": 128, "batch_size": 32, "td_lambda": 0.6, "entropy_coef": 0.06,
    }  # fmt: skip
    network_options = ("lica_mixing_embed_dim", "hypernet_embed_dim")

    def _apply_options(self, values: dict[str, Any]) -> None:
        self._critic_updates_since_copy = 0
        super()._apply_options(values)

    def _maybe_update_target(self) -> None:
        """Hard copy every ``target_update_interval`` critic updates (not episodes)."""
        if self._critic_updates_since_copy >= self.target_update_interval:
            self.policy.update_target()
            self._critic_updates_since_copy = 0

    def train(self) -> None:
        """Critic step, then actor step, on one uniform batch."""
        policy = self.policy
        batch = self.replay_buffer.sample(self.batch_size)  # B = 32 of 128, T + 1 indices
        mask = batch.mask  # [B, T]
        n = mask.sum()
        # critic: Σ m (Q(s_t, onehot(u_t)) - G_t)² / Σ m (no ½), G = TD(λ) on the target critic at the stored u
        onehot = self.onehot_actions(batch)  # [B, T+1, N, A]
        q_taken = policy.critic_value(None, batch.state[:, :-1], onehot[:, :-1])  # [B, T]
        targets = self.critic_targets(batch, self.td_lambda)  # [B, T]
        td_error = (q_taken - targets) * mask
        critic_loss = (td_error**2).sum() / n
        critic_grad = self._gradient_step(critic_loss, policy.critic_optimizer, policy.critic_parameters())
        self._critic_updates_since_copy += 1
        # actor: -J - c·H/sg(H), J = Σ m Q(s_t, [π_t^i]_i) / Σ m; only the actor is stepped
        probs = policy.action_probs(batch.obs, batch.actions, batch.avail)[:, :-1]  # [B, T, N, A]
        objective = (policy.critic_value(None, batch.state[:, :-1], probs) * mask).sum() / n
        entropy = (categorical_entropy(probs).mean(-1) * mask).sum() / n
        actor_loss = -objective + adaptive_entropy_loss(entropy, self.entropy_coef)
        actor_grad = self._gradient_step(actor_loss, policy.optimizer, policy.actor_parameters())
        policy.critic_optimizer.zero_grad(set_to_none=True)
        self.logger.record("train/loss", float(critic_loss.detach()))
        self.logger.record("train/critic_loss", float(critic_loss.detach()))
        self.logger.record("train/td_error_abs", float(td_error.detach().abs().sum() / n))
        self.logger.record("train/actor_loss", float(actor_loss.detach()))
        self.logger.record("train/pi_q_mean", float(objective.detach()))
        self.logger.record("train/entropy", float(entropy.detach()))
        self.logger.record("train/critic_grad_norm", critic_grad)
        self.logger.record("train/actor_grad_norm", actor_grad)
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
