"""``MultiAgentActorCriticAlgorithm``: what VMIX, LICA, DOP and RIIT share (docs/reference/interfaces.md §10.1).

It holds the actor-critic keywords (actor / critic learning rates, λ, entropy coefficient,
network sizes), builds the :class:`~baselines.policies.ActorCriticMixingPolicy`, the on-policy
episode buffer (and, for algorithms with an off-policy stage, the large replay ring beside it),
the ε schedule of the ε-mixed behaviour policies and the collector, and inserts every
iteration's episodes into all of its buffers. Subclasses write ``_train_iteration`` / ``train``.

Continuous actions are refused here (``_check_env``); RIIT overrides the check and runs them with
the policy's deterministic squashed actor (see :class:`~baselines.policies.ActorCriticMixingPolicy`).
"""

from __future__ import annotations

from typing import Any, ClassVar

import torch

from baselines.common.base import MultiAgentAlgorithm
from baselines.common.buffers import EpisodeBatch, MultiAgentEpisodeBuffer, OnPolicyEpisodeBuffer
from baselines.common.exploration import EpsilonSchedule
from baselines.common.options import ACTOR_CRITIC, ACTOR_CRITIC_DEFAULTS, AGENT
from baselines.common.returns import td_lambda_targets
from baselines.common.rollout import EpisodeCollector
from baselines.policies import ActorCriticMixingPolicy, MlpActorCriticMixingPolicy
from depp_envs.core.batched import BatchedMultiAgentEnv


class MultiAgentActorCriticAlgorithm(MultiAgentAlgorithm):
    """Base of the actor-critic algorithms (stochastic decentralised actors + centralised critic).

    Options: :data:`~baselines.common.options.COMMON`, :data:`~baselines.common.options.AGENT` and
    :data:`~baselines.common.options.ACTOR_CRITIC` (``depp options actor-critic`` lists them):
    ``learning_rate`` is the actor's, ``critic_lr`` the critic's; ε-mixing is off unless an
    algorithm sets it (and refused for the ones that sample π itself). A subclass adds its critic's
    options and names them in ``network_options``: they become ``critic_kwargs`` unless that is
    given; its options that go to the policy come from :meth:`_critic_policy_kwargs`.
    """

    policy_aliases: ClassVar[dict[str, type]] = {"RnnPolicy": ActorCriticMixingPolicy, "MlpPolicy": MlpActorCriticMixingPolicy}
    options = (*AGENT, *ACTOR_CRITIC)
    option_defaults = ACTOR_CRITIC_DEFAULTS
    network_kwargs = "critic_kwargs"
    #: critic name in ``baselines.networks.critics.CRITICS``
    critic: ClassVar[str] = "riit"
    #: behaviour policy (``ActorCriticMixingPolicy.action_selector``)
    action_selector: ClassVar[str] = "categorical"

    @classmethod
    def _check_combinations(cls, values: dict[str, Any], given: frozenset[str], owner: str) -> None:
        super()._check_combinations(values, given, owner)
        mixed = [name for name in ("epsilon_start", "epsilon_finish") if values[name]]
        if cls.action_selector == "categorical" and mixed:
            raise ValueError(
                f"{owner}: {' and '.join(f'{n}={values[n]!r}' for n in mixed)}, but {cls.__name__} samples its policy without "
                "ε-mixing (only the ε-mixed algorithms, VMIX and DOP, read epsilon_start / epsilon_finish); leave them 0"
            )

    def _apply_options(self, values: dict[str, Any]) -> None:
        self.off_buffer: MultiAgentEpisodeBuffer | None = None
        super()._apply_options(values)

    # ------------------------------------------------------------------------------ setup
    def _check_env(self, env: BatchedMultiAgentEnv) -> None:
        self._require_discrete_actions(env)

    def _build_policy(self) -> None:
        self.policy = self.policy_class(
            self.observation_space,
            self.action_space,
            self.lr_schedule,
            **self._agent_policy_kwargs(),
            critic=type(self).critic,
            critic_kwargs=self.critic_kwargs,
            action_selector=type(self).action_selector,
            **self._critic_policy_kwargs(),
            **self.policy_kwargs,
        )
        self.exploration_schedule = EpsilonSchedule(self.epsilon_start, self.epsilon_finish, self.exploration_steps)
        self.exploration_rate = self.exploration_schedule(self.num_timesteps)

    def _critic_policy_kwargs(self) -> dict[str, Any]:
        """The policy keywords that come from this algorithm's options: the critic's learning rate here."""
        return {"critic_lr": self.critic_lr}

    def _new_buffer(self, cls: type[MultiAgentEpisodeBuffer], capacity: int, seed_offset: int) -> MultiAgentEpisodeBuffer:
        return cls(
            capacity,
            self.episode_limit,
            self.n_agents,
            self.agent_observation_space,
            self.state_space,
            self.agent_action_space,
            buffer_dtype=self.buffer_dtype,
            device=self.device,
            seed=None if self.seed is None else self.seed + seed_offset,
        )

    def _build_buffers(self) -> None:
        self.replay_buffer = self._new_buffer(OnPolicyEpisodeBuffer, self.buffer_size, 0)
        off_buffer_size = getattr(self, "off_buffer_size", 0)  # an option of the algorithms with an off-policy stage
        self.off_buffer = self._new_buffer(MultiAgentEpisodeBuffer, off_buffer_size, 1) if off_buffer_size else None

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "off_buffer"]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        return ["policy", "policy.optimizer", "policy.critic_optimizer"], []

    def _reset_collector(self) -> None:
        self.collector = EpisodeCollector(self.env, self.policy)
        self.collector.reset(seed=self.seed)

    # ------------------------------------------------------------------------------ iteration
    def _epsilon(self) -> float:
        self.exploration_rate = self.exploration_schedule(self.num_timesteps)
        return self.exploration_rate

    def _collect_and_store(self, callback) -> bool:
        self.policy.set_training_mode(False)
        episodes, infos, keep_going = self.collector.collect(self.n_envs, self._epsilon, self._make_step_hook(callback))
        self.replay_buffer.add(episodes)
        if self.off_buffer is not None:
            self.off_buffer.add(episodes)
        self._record_episodes(infos)
        return keep_going

    # ------------------------------------------------------------------------------ shared pieces of train()
    def onehot_actions(self, batch: EpisodeBatch) -> torch.Tensor:
        """``onehot(u_t) [B, T+1, N, A]`` of the stored actions (zero at padding)."""
        onehot = torch.nn.functional.one_hot(batch.actions, self.n_actions).float()
        valid = torch.arange(batch.max_t + 1, device=onehot.device)[None, :] <= batch.lengths[:, None]
        return onehot * valid[:, :, None, None]

    def action_vectors(self, batch: EpisodeBatch) -> torch.Tensor:
        """The critic's per-agent action vectors of the stored actions: ``onehot(u_t) [B, T+1, N, A]``, or the
        continuous actions ``[B, T+1, N, d]`` themselves (zero at padding either way)."""
        if self.discrete_actions:
            return self.onehot_actions(batch)
        valid = torch.arange(batch.max_t + 1, device=batch.actions.device)[None, :] <= batch.lengths[:, None]
        return batch.actions * valid[:, :, None, None]

    def critic_targets(self, batch: EpisodeBatch, td_lambda: float) -> torch.Tensor:
        """SARSA-style TD(λ) targets ``[B, T]`` from the target critic at the stored actions ``u_t`` (``u_L`` bootstraps)."""
        with torch.no_grad():
            q_bar = self.policy.critic_value(batch.obs, batch.state, self.action_vectors(batch), target=True)  # [B, T+1]
        return td_lambda_targets(batch.reward, batch.terminated, batch.mask, q_bar, self.gamma, td_lambda)
