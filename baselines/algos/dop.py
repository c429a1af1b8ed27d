"""DOP (Wang et al. 2021) with the settings of Hu et al. (docs/reference/algorithms.md §4.9, §5.9, §11.3, §11.9).

A decomposed off-policy critic ``Q_tot = Mix(s, Q_i(u^i))`` (a per-agent network mixed by a
one-layer QMixer) and a policy gradient weighted by the mixer's credits ``k_i(s)``. The critic
learns from a uniform batch of the on-policy ring (TD(λ) targets) concatenated with a uniform
batch of the off-policy ring (tree-backup targets, ``tb_lambda``, ``tb_step``), one gradient step
per time index, and its target is copied every ``target_update_interval`` of those steps; the actor
trains on the latest ``batch_size`` episodes. Behaviour is ε-mixed and the same ε floors the
learning policy. ``critic_lr`` is honoured (the reference ignores it). The values (the paper's,
preset ``dop``) are listed by ``depp options dop``.
"""

from __future__ import annotations

from typing import Any

import torch

from baselines.common.actor_critic import MultiAgentActorCriticAlgorithm
from baselines.common.buffers import EpisodeBatch
from baselines.common.exploration import adaptive_entropy_loss, categorical_entropy
from baselines.common.options import (
    CRITIC_HIDDEN_DIM,
    MIXING_EMBED_DIM,
    OFF_BATCH_SIZE,
    OFF_BUFFER_SIZE,
    TARGET_UPDATE_INTERVAL,
    integer,
    real,
)
from baselines.common.returns import tree_backup_targets


def floored_policy(logits: torch.Tensor, avail: torch.Tensor, epsilon: float) -> torch.Tensor:
    """``π̃ = normalise(avail ⊙ ((1 - ε) softmax(z) + ε / A))`` (softmax over all logits, ``mask_before_softmax=False``)."""
    A = logits.shape[-1]
    probs = (1.0 - epsilon) * torch.softmax(logits, dim=-1) + epsilon / A
    probs = probs * avail.to(probs.dtype)
    return probs / probs.sum(-1, keepdim=True).clamp(min=1e-12)


def _pad_time(x: torch.Tensor, length: int) -> torch.Tensor:
    """Zero-pad dim 1 of ``x`` to ``length``."""
    if x.shape[1] == length:
        return x
    pad = torch.zeros((x.shape[0], length - x.shape[1], *x.shape[2:]), dtype=x.dtype, device=x.device)
    return torch.cat([x, pad], dim=1)


class DOP(MultiAgentActorCriticAlgorithm):
    """Decomposed off-policy critic ``Q_tot = Mix(s, Q_i(u^i))`` and a credit-weighted decomposed policy gradient.

    Options: the actor-critic ones with DOP's defaults (``critic_lr`` honoured, unlike the
    reference; ``target_update_interval`` counts critic gradient steps), and the off-policy ring's,
    the tree-backup and the critic options below; ``depp options dop`` lists them all, and the
    reference's key names are accepted as aliases.
    """

    algo_name = "dop"
    critic = "dop"
    action_selector = "epsilon_multinomial"
    options = (
        TARGET_UPDATE_INTERVAL.but(meaning="critic gradient steps (one per time index of a batch) between hard target copies"),
        OFF_BUFFER_SIZE,
        OFF_BATCH_SIZE,
        real("tb_lambda", 0.93, "λ of the off-policy tree-backup targets", unit=True, keep=True),
        integer("tb_step", 5, "tree-backup horizon N", low=1, keep=True),
        CRITIC_HIDDEN_DIM.but(default=256),
        MIXING_EMBED_DIM,
    )
    option_defaults = {
        "learning_rate": 5e-4, "optimizer": "rmsprop", "critic_lr": 5e-4, "buffer_size": 64, "batch_size": 32,
        "off_buffer_size": 5000, "td_lambda": 0.8, "target_update_interval": 600, "grad_norm_clip": 20.0,
        "exploration_steps": 500_000, "epsilon_start": 0.5, "epsilon_finish": 0.05,
    }  # fmt: skip

    network_options = ("critic_hidden_dim", "mixing_embed_dim")

    @classmethod
    def _check_combinations(cls, values: dict[str, Any], given: frozenset[str], owner: str) -> None:
        super()._check_combinations(values, given, owner)
        if values["off_batch_size"] > values["off_buffer_size"]:
            raise ValueError(
                f"{owner}: off_batch_size ({values['off_batch_size']}) cannot exceed off_buffer_size ({values['off_buffer_size']})"
            )

    def _apply_options(self, values: dict[str, Any]) -> None:
        if values["critic_kwargs"] is None:
            values["critic_kwargs"] = dict(
                critic_hidden_dim=values["critic_hidden_dim"], mixing_embed_dim=values["mixing_embed_dim"], hypernet_layers=1
            )
        self._critic_steps_since_copy = 0
        super()._apply_options(values)

    def _train_iteration(self) -> None:
        if len(self.replay_buffer) < self.batch_size or len(self.off_buffer) < self.off_batch_size:
            return
        for _ in range(self.updates_per_iteration):
            self.policy.set_training_mode(True)
            self.train()

    def _maybe_update_target(self) -> None:
        """Hard copy every ``target_update_interval`` critic gradient steps (checked after each one)."""
        if self._critic_steps_since_copy >= self.target_update_interval:
            self.policy.update_target()
            self._critic_steps_since_copy = 0

    def train(self) -> None:
        """Critic (on + off batches, one step per time index), then the actor on the latest episodes."""
        self.train_critic(self.replay_buffer.sample(self.batch_size), self.off_buffer.sample(self.off_batch_size))
        self.train_actor(self.replay_buffer.latest(self.batch_size))

    def learning_policy(self, batch: EpisodeBatch) -> torch.Tensor:
        """``π̃ [B, T+1, N, A]`` with the current ε as a floor."""
        logits = self.policy.unroll_logits(batch.obs, batch.actions)
        return floored_policy(logits, batch.avail, self.exploration_rate)

    def tree_backup(self, batch: EpisodeBatch) -> torch.Tensor:
        """Off-policy targets ``[B, T]`` (docs/reference/algorithms.md §5.9) from the target critic and the current policy."""
        policy = self.policy
        with torch.no_grad():
            onehot = self.onehot_actions(batch)
            pi = self.learning_policy(batch)  # [B, T+1, N, A]
            q_taken = policy.critic_value(batch.obs, batch.state, onehot, target=True)  # [B, T+1]  Q̄_tot(s_t, u_t)
            expected = policy.critic_value(batch.obs, batch.state, pi, target=True)  # [B, T+1]  E_t
            traces = pi.gather(3, batch.actions.unsqueeze(-1)).squeeze(-1).prod(-1)  # [B, T+1]  c_t = Π_i π̃_i(u_t^i)
            return tree_backup_targets(
                batch.reward, batch.terminated, batch.mask, q_taken, expected, traces, self.gamma, self.tb_lambda, self.tb_step
            )

    def train_critic(self, on_batch: EpisodeBatch, off_batch: EpisodeBatch) -> None:
        """One gradient step per valid time index over the concatenated on- and off-policy batches."""
        policy = self.policy
        on_targets = self.critic_targets(on_batch, self.td_lambda)  # [B_on, T_on]  TD(λ) at the taken actions
        off_targets = self.tree_backup(off_batch)  # [B_off, T_off]
        T = max(on_batch.max_t, off_batch.max_t)
        obs = torch.cat([_pad_time(on_batch.obs[:, :-1], T), _pad_time(off_batch.obs[:, :-1], T)])  # [B, T, N, O]
        state = torch.cat([_pad_time(on_batch.state[:, :-1], T), _pad_time(off_batch.state[:, :-1], T)])  # [B, T, S]
        onehot = torch.cat([_pad_time(self.onehot_actions(b)[:, :-1], T) for b in (on_batch, off_batch)])  # [B, T, N, A]
        targets = torch.cat([_pad_time(on_targets, T), _pad_time(off_targets, T)])  # [B, T]
        mask = torch.cat([_pad_time(on_batch.mask, T), _pad_time(off_batch.mask, T)])  # [B, T]
        losses = []
        for t in range(T):
            m = mask[:, t]
            if m.sum() == 0:
                continue
            q_tot = policy.critic_value(obs[:, t], state[:, t], onehot[:, t])  # [B]
            loss = (m * (q_tot - targets[:, t]) ** 2).sum() / m.sum()  # no ½
            grad_norm = self._gradient_step(loss, policy.critic_optimizer, policy.critic_parameters())
            self._critic_steps_since_copy += 1
            self._maybe_update_target()
            losses.append(float(loss.detach()))
        self.logger.record("train/critic_loss", sum(losses) / max(len(losses), 1))
        self.logger.record("train/loss", sum(losses) / max(len(losses), 1))
        self.logger.record("train/critic_grad_norm", grad_norm)
        self.logger.record("train/target_mean", float((targets * mask).sum() / mask.sum()))

    def train_actor(self, batch: EpisodeBatch) -> None:
        """``-Σ m k_i(s_t) A_t^i log π̃_i(u_t^i) / (n Σ m)`` with ``A`` and ``k`` from the current critic, detached."""
        policy = self.policy
        mask = batch.mask  # [B, T]
        n_steps = mask.sum()
        N = self.n_agents
        pi = self.learning_policy(batch)[:, :-1]  # [B, T, N, A]
        obs, state = batch.obs[:, :-1], batch.state[:, :-1]
        with torch.no_grad():
            qs = policy.critic.agent_qs(obs, state)  # [B, T, N, A]  Q_i(τ_t^i, ·)
            taken_q = qs.gather(3, batch.actions[:, :-1].unsqueeze(-1)).squeeze(-1)  # [B, T, N]
            advantage = taken_q - (pi.detach() * qs).sum(-1)  # [B, T, N]  A_t^i
            credit = policy.critic.mixer.credit_weights(state)  # [B, T, N]  k_i(s_t)
        log_pi = torch.log(pi.gather(3, batch.actions[:, :-1].unsqueeze(-1)).squeeze(-1).clamp(min=1e-12))  # [B, T, N]
        loss = -(credit * advantage * log_pi * mask.unsqueeze(-1)).sum() / (N * n_steps)
        entropy = (categorical_entropy(pi).mean(-1) * mask).sum() / n_steps
        if self.entropy_coef:
            loss = loss + adaptive_entropy_loss(entropy, self.entropy_coef)
        grad_norm = self._gradient_step(loss, policy.optimizer, policy.actor_parameters())
        self.logger.record("train/actor_loss", float(loss.detach()))
        self.logger.record("train/entropy", float(entropy.detach()))
        self.logger.record("train/advantage_mean", float((advantage * mask.unsqueeze(-1)).sum() / (N * n_steps)))
        self.logger.record("train/actor_grad_norm", grad_norm)
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
