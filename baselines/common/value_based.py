"""``ValueDecompositionAlgorithm``: what IQL, VDN, QMIX, Qatten, QPLEX and WQMIX share.

Its options are :data:`baselines.common.options.VALUE_BASED` with the paper's defaults (docs/reference/algorithms.md §7.1); it builds
the :class:`~baselines.policies.ValueMixingPolicy`, the episode replay buffer, the ε schedule
and the collector, and runs the cadence of docs/reference/algorithms.md §6: one training call per iteration
of ``n_envs`` episodes once the buffer holds ``batch_size`` episodes, and a hard target copy
whenever ``target_update_interval`` episodes have passed since the last one (checked after each
training call). It also holds the one TD(λ) training step of the mixing algorithms
(:meth:`train`: QMIX, VDN, Qatten, QPLEX, OW / CW-QMIX): one batch of whole episodes, the agents
unrolled over each episode's valid indices, the mixers run on the valid transitions only, double-Q
greedy actions, TD(λ) targets. A subclass sets ``mixer`` and adds only what makes it that algorithm:
its mixer's extra inputs (:meth:`mixer_context`), its target (:meth:`target_q_tot`) or its loss
(:meth:`td_loss`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import torch

from baselines.common.base import MultiAgentAlgorithm
from baselines.common.buffers import EpisodeBatch, MultiAgentEpisodeBuffer
from baselines.common.exploration import EpsilonSchedule, masked_argmax
from baselines.common.options import AGENT, VALUE_BASED
from baselines.common.returns import td_lambda_targets
from baselines.common.rollout import EpisodeCollector
from baselines.policies import MlpValueMixingPolicy, ValueMixingPolicy
from depp_envs.core.batched import BatchedMultiAgentEnv


@dataclass
class TDBatch:
    """One training call's episodes and what every mixing loss reads of them (B episodes, T transitions).

    ``valid`` lists the valid transitions ``t < L_b`` as flat indices ``b·T + t`` and ``rows`` the
    same transitions among the ``B·(T+1)`` flat indices, ``b·(T+1) + t`` (``rows + 1``: their next
    indices).
    """

    batch: EpisodeBatch
    qs: torch.Tensor  #: [B, T+1, N, A] online utilities
    target_qs: torch.Tensor | None  #: [B, T+1, N, A] target utilities (no gradient); None where unused
    greedy: torch.Tensor  #: [B, T+1, N] ū_t, the greedy available actions
    valid: torch.Tensor  #: [R]
    rows: torch.Tensor  #: [R]

    def at(self, x: torch.Tensor, rows: torch.Tensor) -> torch.Tensor:
        """The ``rows`` of a ``[B, T+1, ...]`` tensor, flattened to ``[R, ...]``."""
        return x.reshape(-1, *x.shape[2:]).index_select(0, rows)

    def scatter(self, values: torch.Tensor) -> torch.Tensor:
        """``[B, T]`` with ``values [R]`` at the valid transitions and 0 on the padding."""
        mask = self.batch.mask
        return mask.new_zeros(mask.numel()).index_copy(0, self.valid, values).view(mask.shape)


class ValueDecompositionAlgorithm(MultiAgentAlgorithm):
    """Base of the value-decomposition algorithms (ε-greedy agents + mixer + TD(λ) targets).

    Options: :data:`~baselines.common.options.COMMON`, :data:`~baselines.common.options.AGENT` and
    :data:`~baselines.common.options.VALUE_BASED` (the paper's defaults, the ``qmix`` preset);
    ``depp options value-based`` lists them. A subclass adds its mixer's options and names them in
    ``network_options``: they become ``mixer_kwargs`` unless that is given.
    """

    policy_aliases: ClassVar[dict[str, type]] = {"RnnPolicy": ValueMixingPolicy, "MlpPolicy": MlpValueMixingPolicy}
    options = (*AGENT, *VALUE_BASED)
    network_kwargs = "mixer_kwargs"
    #: mixer name in ``baselines.networks.mixers.MIXERS`` (None: independent learners)
    mixer: ClassVar[str | None] = None

    @classmethod
    def _check_combinations(cls, values: dict[str, Any], given: frozenset[str], owner: str) -> None:
        super()._check_combinations(values, given, owner)
        if values["q_lambda"]:
            raise ValueError(
                f"{owner}: q_lambda=True is the reference's defective target "
                "(docs/reference/algorithms.md §3, §11.6) and is not offered; td_lambda gives TD(λ) = Peng's Q(λ)"
            )
        if values["use_per"]:
            raise NotImplementedError(f"{owner}: prioritised replay (use_per=True) is not implemented; every preset keeps it off")
        if values["weight_decay"] and "weight_decay" in (values["optimizer_kwargs"] or {}):
            raise ValueError(
                f"{owner}: weight_decay given both as an option ({values['weight_decay']!r}) and in optimizer_kwargs "
                f"({values['optimizer_kwargs']['weight_decay']!r}); give it once"
            )

    def _apply_options(self, values: dict[str, Any]) -> None:
        if values["weight_decay"]:
            values["optimizer_kwargs"] = {**(values["optimizer_kwargs"] or {}), "weight_decay": float(values["weight_decay"])}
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
            mixer=type(self).mixer,
            mixer_kwargs=self.mixer_kwargs,
            **self.policy_kwargs,
        )
        self.exploration_schedule = EpsilonSchedule(self.epsilon_start, self.epsilon_finish, self.exploration_steps)
        self.exploration_rate = self.exploration_schedule(self.num_timesteps)

    def _build_buffers(self) -> None:
        self.replay_buffer = MultiAgentEpisodeBuffer(
            self.buffer_size,
            self.episode_limit,
            self.n_agents,
            self.agent_observation_space,
            self.state_space,
            self.agent_action_space,
            buffer_dtype=self.buffer_dtype,
            device=self.device,
            seed=self.seed,
        )
        if self.verbose >= 1:
            print(
                f"{type(self).__name__}: replay buffer of {self.buffer_size} episodes x {self.episode_limit + 1} indices, "
                f"{self.replay_buffer.nbytes / 2**30:.2f} GiB when full"
            )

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
        self._record_episodes(infos)
        return keep_going

    # ------------------------------------------------------------------------------ the training step
    #: whether the loss reads the target agent's utilities (WQMIX's target comes from its central networks)
    uses_target_agent: ClassVar[bool] = True

    def train(self) -> None:
        """One gradient step of ``½ Σ m (Q_tot(s_t, u_t) − y_t)² / Σ m`` on a batch of whole episodes.

        ``y`` is the TD(λ) target over ``Q̄_{t+1}`` (:meth:`target_q_tot`); both mixers run on the
        valid transitions only (the loss is the one over the padded batch, where padding is masked).
        """
        policy = self.policy
        td = self.td_batch()
        batch, mask = td.batch, td.batch.mask
        q_tot = td.scatter(self.joint_q_values_at(td, td.rows, td.qs, batch.actions))  # [B, T]  Q_tot(s_t, u_t)
        with torch.no_grad():
            target_tot = self.target_q_tot(td)  # [B, T+1]  Q̄_t
        targets = td_lambda_targets(batch.reward, batch.terminated, mask, target_tot, self.gamma, self.td_lambda)  # [B, T]  y_t
        loss, td_error = self.td_loss(td, q_tot, targets, target_tot)
        grad_norm = self._gradient_step(loss, policy.optimizer, policy.trainable_parameters())
        self.log_train(loss, td_error, mask, q_tot.detach(), targets, grad_norm)

    def td_batch(self) -> TDBatch:
        """Sample ``batch_size`` episodes and unroll the agents over them."""
        batch = self.replay_buffer.sample(self.batch_size)  # B episodes, T + 1 indices
        mask = batch.mask  # [B, T]  m_t = 1[t < L_b]
        T = mask.shape[1]
        qs, target_qs = self.agent_q_values(batch, target=self.uses_target_agent)
        with torch.no_grad():
            chooser = qs.detach() if self.double_q or target_qs is None else target_qs
            greedy = masked_argmax(chooser, batch.avail)  # [B, T+1, N]  ū_t
        valid = mask.reshape(-1).nonzero().squeeze(-1)  # b·T + t
        rows = valid + torch.div(valid, T, rounding_mode="floor")  # b·(T+1) + t
        return TDBatch(batch, qs, target_qs, greedy, valid, rows)

    def joint_q_values_at(
        self, td: TDBatch, rows: torch.Tensor, agent_qs: torch.Tensor, actions: torch.Tensor, target: bool = False
    ) -> torch.Tensor:
        """``Q_tot [R]`` at the flat ``rows`` of the joint ``actions [B, T+1, N]`` given utilities ``[B, T+1, N, A]``."""
        batch = td.batch
        return self.joint_q_values(
            td.at(agent_qs, rows), td.at(actions, rows), td.at(batch.state, rows), td.at(batch.obs, rows), td.at(batch.avail, rows),
            target=target,
        )  # fmt: skip

    def target_q_tot(self, td: TDBatch) -> torch.Tensor:
        """``Q̄ [B, T+1]``: the target mixer at ``(s_{t+1}, Q̄_i(τ_{t+1}, ū_{t+1}))`` in column t + 1 (column 0 is never read)."""
        next_values = td.scatter(self.joint_q_values_at(td, td.rows + 1, td.target_qs, td.greedy, target=True))  # [B, T]  Q̄_{t+1}
        return torch.cat([next_values.new_zeros(next_values.shape[0], 1), next_values], dim=1)

    def td_loss(
        self, td: TDBatch, q_tot: torch.Tensor, targets: torch.Tensor, target_tot: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """``(loss, masked TD error [B, T])``: ``½ Σ m (Q_tot − y)² / Σ m``."""
        mask = td.batch.mask
        td_error = (q_tot - targets) * mask
        return 0.5 * (td_error**2).sum() / mask.sum(), td_error

    # ------------------------------------------------------------------------------ shared pieces of train()
    def agent_q_values(self, batch: EpisodeBatch, target: bool = True) -> tuple[torch.Tensor, torch.Tensor | None]:
        """Online utilities (with gradients) and target utilities (without), both ``[B, T+1, N, A]``.

        The agent inputs are built once for both networks, the target network runs under
        ``no_grad``, and each episode is unrolled over its ``L_b + 1`` valid indices only
        (:meth:`RNNAgent.unroll` with ``lengths``): the values at later indices are meaningless,
        and nothing reads them (every loss and target masks them out).
        """
        policy = self.policy
        B, T1, N = batch.obs.shape[0], batch.obs.shape[1], self.n_agents
        x = policy.sequence_inputs(batch.obs, batch.actions)  # [B·N, T+1, in], rows b-major
        lengths = (batch.lengths + 1).clamp(max=T1).repeat_interleave(N)  # valid indices per agent row

        def per_agent(q: torch.Tensor) -> torch.Tensor:  # [B·N, T+1, A] -> [B, T+1, N, A]
            return q.view(B, N, T1, -1).permute(0, 2, 1, 3)

        qs = per_agent(policy.agent.unroll(x, lengths))
        if not target:
            return qs, None
        with torch.no_grad():
            target_qs = per_agent(policy.target_agent.unroll(x, lengths))
        return qs, target_qs

    def double_q_targets(self, batch: EpisodeBatch, online_qs: torch.Tensor, target_qs: torch.Tensor | None = None) -> torch.Tensor:
        """Target agent utilities at the greedy actions ``[B, T+1, N]`` (docs/reference/algorithms.md §2.4).

        ``ū = argmax over available actions`` of the online ``online_qs`` (detached) when ``double_q``,
        else of the target network itself; the value comes from the target agent (``target_qs``
        when already computed, e.g. by :meth:`agent_q_values`).
        """
        with torch.no_grad():
            if target_qs is None:
                target_qs = self.policy.unroll(batch.obs, batch.actions, target=True)  # [B, T+1, N, A]
            chooser = online_qs.detach() if self.double_q else target_qs
            greedy = masked_argmax(chooser, batch.avail)  # [B, T+1, N]
            return target_qs.gather(3, greedy.unsqueeze(-1)).squeeze(-1)

    def mixer_context(
        self, obs: torch.Tensor, states: torch.Tensor, agent_qs: torch.Tensor, actions: torch.Tensor, avail: torch.Tensor | None = None
    ) -> dict[str, torch.Tensor]:
        """Extra mixer inputs beyond the chosen utilities (none here; Qatten and QPLEX override).

        Shapes share leading dims ``[...]``: ``obs [..., N, O]``, ``states [..., S]``, all-action
        utilities ``agent_qs [..., N, A]``, joint actions ``actions [..., N]``, ``avail [..., N, A]``.
        """
        return {}

    def joint_q_values(
        self,
        agent_qs: torch.Tensor,
        actions: torch.Tensor,
        states: torch.Tensor,
        obs: torch.Tensor,
        avail: torch.Tensor | None = None,
        target: bool = False,
    ) -> torch.Tensor:
        """``Q_tot [...]`` of the joint ``actions [..., N]`` given all-action utilities ``agent_qs [..., N, A]``."""
        chosen = agent_qs.gather(-1, actions.unsqueeze(-1)).squeeze(-1)  # [..., N]
        context = self.mixer_context(obs, states, agent_qs, actions, avail)
        return self.policy.mix(chosen, states, target=target, **context)

    def log_train(
        self, loss: torch.Tensor, td_error: torch.Tensor, mask: torch.Tensor, chosen: torch.Tensor, targets: torch.Tensor, grad_norm: float
    ) -> None:
        """Record ``train/loss``, ``td_error_abs``, ``q_taken_mean``, ``target_mean``, ``grad_norm`` and ``n_updates``."""
        n = mask.sum().clamp(min=1.0)
        self.logger.record("train/loss", float(loss.detach()))
        self.logger.record("train/td_loss", float(loss.detach()))
        self.logger.record("train/td_error_abs", float((td_error.detach().abs() * mask).sum() / n))
        self.logger.record("train/q_taken_mean", float((chosen * mask).sum() / n))
        self.logger.record("train/target_mean", float((targets * mask).sum() / n))
        self.logger.record("train/grad_norm", grad_norm)
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
