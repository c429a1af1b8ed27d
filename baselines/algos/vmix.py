"""VMIX (Su et al. 2021) with the settings of Hu et al. (docs/reference/algorithms.md §2.3, §4.10, §5.7).

An advantage actor-critic whose state value is mixed: each agent's GRU has a logit head and a
value head ``V_i``, and a QMixer over the state mixes them into ``V_tot(s)`` (``monotonic=False``
is the ablation). One optimiser steps agents and mixer together on the ``batch_size`` newest
episodes of a ring of ``buffer_size``: TD(λ) returns on the online ``V_tot`` (no target network),
the advantage ``sg(G_t) - V_tot(s_t)`` shared by all agents, a value loss weighted by ``vf_coef``
and a fixed entropy bonus ``ent_coef``; behaviour is ε-mixed. The values (the paper's, preset
``vmix``) are listed by ``depp options vmix``.
"""

from __future__ import annotations

from typing import Any, ClassVar

import torch

from baselines.common.actor_critic import MultiAgentActorCriticAlgorithm
from baselines.common.exploration import categorical_entropy, masked_softmax
from baselines.common.options import QMIXER, real
from baselines.common.returns import td_lambda_targets
from baselines.policies import MlpValueMixingActorPolicy, ValueMixingActorPolicy


class VMIX(MultiAgentActorCriticAlgorithm):
    """Advantage actor-critic with the state value mixed monotonically: ``V_tot(s) = Mix(s, V_1..V_n)``.

    Options: the actor-critic ones with VMIX's defaults (one optimiser at ``learning_rate``, so no
    ``critic_lr``; no target network, so no ``target_update_interval``; the fixed ``ent_coef`` in
    place of ``entropy_coef``), and the value mixer's below; ``depp options vmix`` lists them all,
    and the reference's key names are accepted as aliases.
    """

    algo_name = "vmix"
    critic = "vmix"
    action_selector = "epsilon_multinomial"
    policy_aliases: ClassVar[dict[str, type]] = {"RnnPolicy": ValueMixingActorPolicy, "MlpPolicy": MlpValueMixingActorPolicy}
    options = (
        real("vf_coef", 0.1, "weight of the value loss", low=0, keep=True),
        real("ent_coef", 0.01, "fixed entropy coefficient (in place of `entropy_coef`)", low=0, keep=True),
        *QMIXER,
    )
    #: one optimiser, at learning_rate; no target network; a fixed entropy coefficient (ent_coef)
    without_options = ("target_update_interval", "critic_lr", "entropy_coef")
    option_defaults = {
        "optimizer": "rmsprop", "buffer_size": 8, "batch_size": 8, "td_lambda": 0.8,
        "exploration_steps": 100_000, "epsilon_start": 0.5, "epsilon_finish": 0.0,
    }  # fmt: skip
    network_options = ("mixing_embed_dim", "hypernet_embed", "hypernet_layers", "monotonic", "positive")

    def _critic_policy_kwargs(self) -> dict[str, Any]:
        return {}  # the policy's one optimiser runs at learning_rate

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        return ["policy", "policy.optimizer"], []

    def _maybe_update_target(self) -> None:
        """No target network."""

    def train(self) -> None:
        """One A2C step on the ``batch_size`` newest episodes."""
        policy = self.policy
        batch = self.replay_buffer.latest(self.batch_size)  # B = 8 newest episodes, T + 1 indices
        mask = batch.mask  # [B, T]
        n = mask.sum()
        N = self.n_agents
        logits, values = policy.unroll_logits_values(batch.obs, batch.actions)  # [B, T+1, N, A], [B, T+1, N]
        v_tot = policy.mix_values(values, batch.state)  # [B, T+1]  V_tot(s_t)
        returns = td_lambda_targets(batch.reward, batch.terminated, mask, v_tot.detach(), self.gamma, self.td_lambda)  # [B, T]  G_t
        advantage = (returns - v_tot[:, :-1]).detach()  # [B, T]  A_t = sg(G_t) - V_tot(s_t), shared by all agents
        probs = masked_softmax(logits, batch.avail)[:, :-1]  # [B, T, N, A]  π (not the ε-mixed behaviour)
        taken = probs.gather(3, batch.actions[:, :-1].unsqueeze(-1)).squeeze(-1)  # [B, T, N]  π_i(u_t^i)
        log_pi = torch.log(taken.clamp(min=1e-12)) * mask.unsqueeze(-1)
        policy_loss = -(advantage.unsqueeze(-1) * log_pi).sum() / (N * n)  # -Σ m A Σ_i log π_i / (n Σ m)
        value_loss = (((v_tot[:, :-1] - returns) * mask) ** 2).sum() / n  # Σ m (V_tot - G)² / Σ m
        entropy = (categorical_entropy(probs).mean(-1) * mask).sum() / n  # H̄
        loss = policy_loss + self.vf_coef * value_loss - self.ent_coef * entropy
        grad_norm = self._gradient_step(loss, policy.optimizer, policy.actor_parameters() + policy.critic_parameters())
        self.logger.record("train/loss", float(loss.detach()))
        self.logger.record("train/policy_loss", float(policy_loss.detach()))
        self.logger.record("train/value_loss", float(value_loss.detach()))
        self.logger.record("train/entropy", float(entropy.detach()))
        self.logger.record("train/advantage_mean", float((advantage * mask).sum() / n))
        self.logger.record("train/grad_norm", grad_norm)
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
