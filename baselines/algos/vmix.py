"""VMIX (Su et al. 2021) with the settings of Hu et al. (docs/reference/algorithms.md §2.3, §4.10, §5.7).

Hyperparameters (paper defaults = preset ``vmix``): one RMSprop (α 0.99, eps 1e-8), lr 1e-3, over
agents and mixer; buffer 8 = batch 8, so each update uses exactly the 8 newest episodes; TD(λ = 0.8)
on the online ``V_tot`` (no target network); ``vf_coef`` 0.1, fixed ``ent_coef`` 0.01; behaviour
ε-mixed with ε 0.5 -> 0 over 100k steps; value mixer = QMixer with 2 hypernet layers, E 32, Hh 64,
``abs`` (``monotonic=False`` is the ablation); GRU 64; clip 10; γ 0.99.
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

    Options: the actor-critic ones with VMIX's defaults (one optimiser at ``learning_rate``; the
    fixed ``ent_coef`` in place of ``entropy_coef``), and the value mixer's below (``depp options vmix``).
    """

    algo_name = "vmix"
    critic = "vmix"
    action_selector = "epsilon_multinomial"
    policy_aliases: ClassVar[dict[str, type]] = {"RnnPolicy": ValueMixingActorPolicy, "MlpPolicy": MlpValueMixingActorPolicy}
    options = (
        real("vf_coef", 0.1, "weight of the value loss", keep=True),
        real("ent_coef", 0.01, "fixed entropy coefficient (in place of `entropy_coef`)", keep=True),
        *QMIXER,
    )
    without_options = ("entropy_coef", "critic_lr")  # one optimiser, at learning_rate
    option_defaults = {
        "optimizer": "rmsprop", "buffer_size": 8, "batch_size": 8, "td_lambda": 0.8,
        "exploration_steps": 100_000, "epsilon_start": 0.5, "epsilon_finish": 0.0,
    }  # fmt: skip
    network_options = ("mixing_embed_dim", "hypernet_embed", "hypernet_layers", "monotonic", "positive")

    def _apply_options(self, values: dict[str, Any]) -> None:
        self.monotonic = bool(values["monotonic"])
        self.entropy_coef = float(values["ent_coef"])
        super()._apply_options(values)
        self.critic_lr = MultiAgentActorCriticAlgorithm.option_table["critic_lr"].default  # the policy's one optimiser does not read it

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
