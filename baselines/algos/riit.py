"""RIIT (Hu et al. 2021), the paper's own actor-critic (docs/reference/algorithms.md §4.8, §5.10, §5.11).

Every iteration's episodes go into **both** buffers: the on-policy ring of ``buffer_size`` (its
latest ``batch_size`` train) and the off-policy ring of ``off_buffer_size`` (uniform batches of
``off_batch_size``). The critic is a per-agent MLP on ``[o^i, id, p^i]`` mixed by the QMixer
(``monotonic=False`` is the ablation); it learns SARSA-style TD(λ) targets on the on-policy batch
and one-step targets on the off-policy one, and the actors maximise ``Q_tot(s, π_1..π_n)``
end-to-end plus an adaptive entropy term (``entropy_coef``). ``riit_online=True``: no off-policy
stage (no off-policy ring), uniform batches of the on-policy ring, target copy after every
training call. The values (the paper's, preset ``riit``) are listed by ``depp options riit``.

Continuous actions (an extension, docs/reference/algorithms.md §5.10 allows it; FACMAC-style, for
``depp/ContinuousPP-3a-v0``): the actor is deterministic, ``μ = mid + half · tanh(z)`` inside the
action Box, and the critic's ``p^i`` is the continuous action itself (stored actions in the critic
update, ``μ`` in the actor update). Behaviour adds Gaussian noise ``act_noise · half`` and clamps
to the bounds, so stored = executed. The actor loss is ``-Σ m Q_tot(s_t, μ_t) / Σ m`` plus
``action_reg · mean(z²)`` against tanh saturation. A deterministic policy has no entropy:
``entropy_coef`` defaults to 0.03 with discrete actions and 0 with continuous ones, and a non-zero
value with continuous actions is an error. Preset ``riit_cpp``.
"""

from __future__ import annotations

from typing import Any

import torch

from baselines.common.actor_critic import MultiAgentActorCriticAlgorithm
from baselines.common.buffers import EpisodeBatch
from baselines.common.exploration import adaptive_entropy_loss, categorical_entropy
from baselines.common.options import CRITIC_HIDDEN_DIM, OFF_BATCH_SIZE, OFF_BUFFER_SIZE, QMIXER, flag, mapping, real
from depp_envs.core.batched import BatchedMultiAgentEnv

#: the adaptive entropy coefficient with discrete actions when ``entropy_coef`` is not given
DISCRETE_ENTROPY_COEF = 0.03


class RIIT(MultiAgentActorCriticAlgorithm):
    """Monotonic mixing critic ``Q_tot(s, π_1..π_n)``; actors maximise it end-to-end, plus adaptive entropy.

    Options: the actor-critic ones with RIIT's defaults, and the off-policy ring's, the continuous
    actions' and the critic's below; ``depp options riit`` lists them all, and the reference's key
    names (``lambd``, ``rnn_hidden_dim``, ...) are accepted as aliases.
    """

    algo_name = "riit"
    critic = "riit"
    action_selector = "categorical"
    options = (
        mapping("optimizer_kwargs", "keyword arguments of the torch optimisers; None: `{'eps': 1e-7}` (the paper's Adam)"),
        OFF_BUFFER_SIZE,
        OFF_BATCH_SIZE,
        real(
            "entropy_coef", None, "c of `-c·H/sg(H)`; None: 0.03 with discrete actions, 0 with continuous ones "
            "(a deterministic actor; non-zero is refused there)", low=0, keep=True,
        ),
        real("act_noise", 0.1, "continuous actions: Gaussian exploration noise std over the action Box's half-width", low=0, keep=True),
        real("action_reg", 1e-3, "continuous actions: coefficient of `mean(z²)` on the actor's pre-tanh outputs", low=0, keep=True),
        CRITIC_HIDDEN_DIM.but(meaning="width of the per-agent critic MLP"),
        *QMIXER,
        flag(
            "riit_online", False, "the `riit_online` variant: no off-policy stage (`off_buffer_size` 0), target copy after every "
            "training call", keep=True,
        ),
    )  # fmt: skip
    option_defaults = {"buffer_size": 128, "batch_size": 32, "off_buffer_size": 5000, "hypernet_layers": 1}
    network_options = (
        "critic_hidden_dim", "obs_agent_id", "mixing_embed_dim", "hypernet_layers", "hypernet_embed", "monotonic", "positive",
    )  # fmt: skip

    @classmethod
    def _check_combinations(cls, values: dict[str, Any], given: frozenset[str], owner: str) -> None:
        super()._check_combinations(values, given, owner)
        if values["riit_online"]:
            if "off_buffer_size" in given and values["off_buffer_size"]:
                raise ValueError(
                    f"{owner}: off_buffer_size={values['off_buffer_size']!r} with riit_online=True, which has no off-policy "
                    "stage; leave off_buffer_size out or 0"
                )
        elif values["off_batch_size"] > values["off_buffer_size"]:
            raise ValueError(
                f"{owner}: off_batch_size ({values['off_batch_size']}) cannot exceed off_buffer_size ({values['off_buffer_size']})"
            )

    def _apply_options(self, values: dict[str, Any]) -> None:
        entropy_coef = values["entropy_coef"]
        # None until an env says which: 0.03 (discrete) or 0 (continuous); see _check_env
        self._entropy_coef_arg = None if entropy_coef is None else float(entropy_coef)
        values["entropy_coef"] = DISCRETE_ENTROPY_COEF if entropy_coef is None else entropy_coef
        if values["riit_online"]:
            values["off_buffer_size"] = 0  # the default's ring is not built: no off-policy stage
        if values["optimizer_kwargs"] is None:
            values["optimizer_kwargs"] = {"eps": 1e-7}
        super()._apply_options(values)

    def _critic_policy_kwargs(self) -> dict[str, Any]:
        return {**super()._critic_policy_kwargs(), "act_noise": self.act_noise}

    def _check_env(self, env: BatchedMultiAgentEnv) -> None:
        """Discrete or continuous actions; resolves ``entropy_coef`` for continuous ones (no entropy there)."""
        if env.discrete:
            return
        given = getattr(self, "_entropy_coef_arg", None)
        if given:
            raise ValueError(
                f"RIIT: entropy_coef={given} with continuous actions ({type(env).__name__} has {env.action_space}); the "
                "continuous actor is deterministic and has no entropy, so leave entropy_coef unset or 0 "
                "(preset 'riit_cpp' for depp/ContinuousPP), or use the env's discrete action mode"
            )
        self.entropy_coef = 0.0

    # ------------------------------------------------------------------------------ the two-stage procedure
    def _train_iteration(self) -> None:
        """Paper Algorithm 1, after the iteration's episodes went into both buffers."""
        for _ in range(self.updates_per_iteration):
            self.policy.set_training_mode(True)
            trained = self.train()
            if self.riit_online:
                if trained:
                    self.policy.update_target()  # riit_online: target copy after every training call
            else:
                self._maybe_update_target()

    def train(self) -> bool:
        """One iteration's stages; returns whether the on-policy stage ran."""
        if self.riit_online:
            if len(self.replay_buffer) < self.batch_size:
                return False
            batch = self.replay_buffer.sample(self.batch_size)  # uniform 32 of 128
        else:
            # 1. off-policy stage: critic only, λ = 0, uniform 64 of 5000 (once 128 episodes, and at least 64, are stored)
            if len(self.off_buffer) >= max(self.buffer_size, self.off_batch_size):
                self.train_critic(self.off_buffer.sample(self.off_batch_size), td_lambda=0.0)
            if len(self.replay_buffer) < self.buffer_size:
                return False
            batch = self.replay_buffer.latest(self.batch_size)  # 2. on-policy stage: the latest 32 of 128
        self.train_critic(batch, td_lambda=self.td_lambda)
        self.train_actor(batch)
        return True

    def train_critic(self, batch: EpisodeBatch, td_lambda: float) -> float:
        """One critic step: ``½ Σ m (Q_tot(s_t, onehot(u_t)) - y_t)² / Σ m`` (critic and its mixer only; ``u_t`` itself if continuous)."""
        policy = self.policy
        mask = batch.mask  # [B, T]
        action_vecs = self.action_vectors(batch)  # [B, T+1, N, A] one-hots (or [B, T+1, N, d] continuous actions)
        q_tot = policy.critic_value(batch.obs[:, :-1], batch.state[:, :-1], action_vecs[:, :-1])  # [B, T]
        targets = self.critic_targets(batch, td_lambda)  # [B, T]  SARSA TD(λ) on the target critic
        td_error = (q_tot - targets) * mask
        loss = 0.5 * (td_error**2).sum() / mask.sum()
        grad_norm = self._gradient_step(loss, policy.critic_optimizer, policy.critic_parameters())
        n = mask.sum()
        self.logger.record("train/critic_loss", float(loss.detach()))
        self.logger.record("train/loss", float(loss.detach()))
        self.logger.record("train/td_error_abs", float(td_error.detach().abs().sum() / n))
        self.logger.record("train/q_taken_mean", float((q_tot.detach() * mask).sum() / n))
        self.logger.record("train/target_mean", float((targets * mask).sum() / n))
        self.logger.record("train/critic_grad_norm", grad_norm)
        return float(loss.detach())

    def train_actor(self, batch: EpisodeBatch) -> float:
        """One actor step: ``-Σ m Q_tot(s_t, [π_t^i]_i) / Σ m - c·H/sg(H)`` (actor parameters only)."""
        if not self.discrete_actions:
            return self.train_continuous_actor(batch)
        policy = self.policy
        mask = batch.mask  # [B, T]
        n = mask.sum()
        probs = policy.action_probs(batch.obs, batch.actions, batch.avail)[:, :-1]  # [B, T, N, A]  π, unavailable = 0
        q_pi = policy.critic_value(batch.obs[:, :-1], batch.state[:, :-1], probs)  # [B, T]  Q_tot(s, π)
        objective = (q_pi * mask).sum() / n  # J
        entropy = (categorical_entropy(probs).mean(-1) * mask).sum() / n  # H: masked mean of per-agent entropies
        loss = -objective + adaptive_entropy_loss(entropy, self.entropy_coef)
        grad_norm = self._gradient_step(loss, policy.optimizer, policy.actor_parameters())
        policy.critic_optimizer.zero_grad(set_to_none=True)  # what reached the critic through J never updates it
        self.logger.record("train/actor_loss", float(loss.detach()))
        self.logger.record("train/pi_q_mean", float(objective.detach()))
        self.logger.record("train/entropy", float(entropy.detach()))
        self.logger.record("train/actor_grad_norm", grad_norm)
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        return float(loss.detach())

    def train_continuous_actor(self, batch: EpisodeBatch) -> float:
        """One deterministic-actor step: ``-Σ m Q_tot(s_t, [μ_t^i]_i) / Σ m + action_reg · mean(z²)`` (actor parameters only)."""
        policy = self.policy
        mask = batch.mask  # [B, T]
        n = mask.sum()
        mu, z = policy.unroll_actions(batch.obs, batch.actions)  # [B, T+1, N, d]: μ inside the bounds, z before tanh
        mu, z = mu[:, :-1], z[:, :-1]
        q_mu = policy.critic_value(batch.obs[:, :-1], batch.state[:, :-1], mu)  # [B, T]  Q_tot(s, μ)
        objective = (q_mu * mask).sum() / n  # J
        preact = ((z**2).mean((-1, -2)) * mask).sum() / n  # masked mean of z² over agents and action dims
        loss = -objective + self.action_reg * preact
        grad_norm = self._gradient_step(loss, policy.optimizer, policy.actor_parameters())
        policy.critic_optimizer.zero_grad(set_to_none=True)  # what reached the critic through J never updates it
        with torch.no_grad():
            saturated = float(((mu.abs() > 0.99 * policy._action_half).float().mean((-1, -2)) * mask).sum() / n)
        self.logger.record("train/actor_loss", float(loss.detach()))
        self.logger.record("train/pi_q_mean", float(objective.detach()))
        self.logger.record("train/preact_sq_mean", float(preact.detach()))
        self.logger.record("train/action_saturation", saturated)
        self.logger.record("train/actor_grad_norm", grad_norm)
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        return float(loss.detach())
