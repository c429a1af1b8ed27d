"""``ValueMixingPolicy``: shared agent Q-network + mixer + their target copies + one optimiser.

Used by IQL (no mixer), VDN, QMIX, Qatten and QPLEX (a mixer name and its keyword arguments
are all they add); :class:`WeightedQMIXPolicy` adds WQMIX's central agent and central mixer.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import torch
from gymnasium import spaces

from baselines.common.exploration import epsilon_greedy
from baselines.networks import fast_act
from baselines.networks.agents import build_agent
from baselines.networks.mixers import CentralQMixer, build_mixer
from baselines.policies.base import MultiAgentPolicy


class ValueMixingPolicy(MultiAgentPolicy):
    """Agent utilities ``Q_i(τ^i, ·)`` and a mixer ``Q_tot = Mix(s, Q_1..Q_n)``.

    Args:
        mixer: a name of :data:`baselines.networks.mixers.MIXERS` or None (independent learners).
        mixer_kwargs: the mixer's keyword arguments (``mixing_embed_dim``, ``hypernet_embed``, ``monotonic``, ...).
        (others): see :class:`MultiAgentPolicy`.
    """

    default_agent = "rnn"
    #: act through :mod:`baselines.networks.fast_act` where it applies (set False to use the torch path)
    compiled_acting = True

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Any,
        *,
        mixer: str | None = "qmix",
        mixer_kwargs: dict[str, Any] | None = None,
        agent: str | None = None,
        **kwargs: Any,
    ) -> None:
        super().__init__(observation_space, action_space, lr_schedule, agent=agent or self.default_agent, **kwargs)
        self.mixer_name = mixer
        self.mixer_kwargs = dict(mixer_kwargs or {})
        self.agent = build_agent(
            self.agent_kind,
            self.input_dim,
            self.n_actions,
            hidden_size=self.hidden_size,
            use_layer_norm=self.use_layer_norm,
            use_orthogonal=self.use_orthogonal,
            gain=self.gain,
        )
        self.mixer = build_mixer(mixer, self.n_agents, self.state_dim, **self.mixer_kwargs)
        self.target_agent = copy.deepcopy(self.agent).requires_grad_(False)
        self.target_mixer = copy.deepcopy(self.mixer).requires_grad_(False) if self.mixer is not None else None
        self._build_extra_networks()
        opt_kwargs = dict(self.optimizer_kwargs)
        opt_kwargs.setdefault("foreach", True)  # multi-tensor update: same maths, fewer kernel launches
        self.optimizer = self.optimizer_class(self.trainable_parameters(), lr=lr_schedule(1), **opt_kwargs)

    @property
    def _fast_act(self) -> bool:
        return self.compiled_acting and self.discrete_actions and fast_act.supports(self.agent)

    def _build_extra_networks(self) -> None:
        """Hook for subclasses: networks (and their targets) built before the optimiser sees the parameters."""

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(mixer=self.mixer_name, mixer_kwargs=self.mixer_kwargs)
        return data

    def trainable_parameters(self) -> list[torch.nn.Parameter]:
        """Agent and mixer parameters (what the optimiser steps; targets excluded)."""
        params = list(self.agent.parameters())
        if self.mixer is not None:
            params += list(self.mixer.parameters())
        return params

    def update_target(self) -> None:
        """Hard copy online -> target networks."""
        self.target_agent.load_state_dict(self.agent.state_dict())
        if self.mixer is not None:
            self.target_mixer.load_state_dict(self.mixer.state_dict())

    def set_training_mode(self, mode: bool) -> None:
        if getattr(self, "_mode", None) == mode:
            return  # recursing over every submodule on each call is measurable in the hot loop
        super().set_training_mode(mode)
        self.target_agent.train(False)
        if self.target_mixer is not None:
            self.target_mixer.train(False)
        self._mode = mode

    # ------------------------------------------------------------------------------ acting
    def act(
        self, obs: np.ndarray, last_actions: np.ndarray, avail: np.ndarray, hidden: torch.Tensor, epsilon: float, deterministic: bool
    ) -> tuple[np.ndarray, torch.Tensor]:
        """ε-greedy (or greedy) actions over available actions, one batched forward for all agents.

        With numba, a float32 CPU ``RNNAgent`` without layer norm and discrete actions this is one
        compiled call (:func:`baselines.networks.fast_act.act_step`, same computation and random draws).
        """
        if self._fast_act:
            eps = 0.0 if deterministic else epsilon
            return fast_act.act_step(
                self.agent, obs, last_actions, avail, hidden, eps, self.n_actions, self.obs_last_action, self.obs_agent_id
            )
        with torch.no_grad():
            dev = self.device
            obs_t = torch.as_tensor(obs, dtype=torch.float32, device=dev)
            E = obs_t.shape[0]
            x = self.step_inputs(obs_t, torch.as_tensor(np.asarray(last_actions), dtype=torch.int64, device=dev))
            q, hidden = self.agent.step(x, hidden)
            avail_t = torch.as_tensor(np.asarray(avail), device=dev).reshape(E * self.n_agents, self.n_actions)
            actions = epsilon_greedy(q, avail_t, 0.0 if deterministic else epsilon)
        return actions.view(E, self.n_agents).cpu().numpy(), hidden

    def q_values(self, obs: np.ndarray, last_actions: np.ndarray, hidden: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Agent Q-values ``[E, N, A]`` and the new hidden state for one step."""
        with torch.no_grad():
            obs_t = torch.as_tensor(obs, dtype=torch.float32, device=self.device)
            x = self.step_inputs(obs_t, torch.as_tensor(np.asarray(last_actions), dtype=torch.int64, device=self.device))
            q, hidden = self.agent.step(x, hidden)
        return q.view(obs_t.shape[0], self.n_agents, self.n_actions), hidden

    # ------------------------------------------------------------------------------ training
    def unroll(self, obs: torch.Tensor, actions: torch.Tensor, target: bool = False) -> torch.Tensor:
        """Q-values ``[B, T+1, N, A]`` over a padded batch from a zero hidden state (online or target agent)."""
        B, T1 = obs.shape[0], obs.shape[1]
        x = self.sequence_inputs(obs, actions)
        net = self.target_agent if target else self.agent
        q = net.unroll(x)  # [B·N, T+1, A]
        return q.view(B, self.n_agents, T1, self.n_actions).permute(0, 2, 1, 3)

    def mix(self, chosen_qs: torch.Tensor, states: torch.Tensor, target: bool = False, **context: torch.Tensor) -> torch.Tensor:
        """``Q_tot [B, T]`` from chosen utilities ``[B, T, N]`` and states ``[B, T, S]`` (IQL: the utilities unchanged).

        ``context`` goes to mixers that need more inputs (Qatten's ``agent_features``, QPLEX's
        ``actions_onehot`` and ``max_qs``).
        """
        mixer = self.target_mixer if target else self.mixer
        if mixer is None:
            return chosen_qs
        return mixer(chosen_qs, states, **context)


class MlpValueMixingPolicy(ValueMixingPolicy):
    """``ValueMixingPolicy`` with the feed-forward agent (no recurrent memory)."""

    default_agent = "mlp"


class WeightedQMIXPolicy(ValueMixingPolicy):
    """WQMIX's four networks: QMIX agents + monotonic mixer (acting) and a central agent + unrestricted mixer.

    The central agent has the shape of the QMIX agent (same kind and inputs) with
    ``A · central_action_embed`` outputs and ``central_rnn_hidden_dim`` hidden units; the central
    mixer is :class:`~baselines.networks.mixers.CentralQMixer`. One optimiser steps all four
    (docs/reference/algorithms.md §5.6); :meth:`update_target` copies all four.

    Args:
        central_rnn_hidden_dim: hidden size of the central agent (64).
        central_mixing_embed_dim: width of the central mixer (256).
        central_action_embed: values per agent and action of the central agent (1).
        (others): see :class:`ValueMixingPolicy` (``mixer`` is ``"qmixer"`` for WQMIX).
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Any,
        *,
        central_rnn_hidden_dim: int = 64,
        central_mixing_embed_dim: int = 256,
        central_action_embed: int = 1,
        **kwargs: Any,
    ) -> None:
        self.central_rnn_hidden_dim = int(central_rnn_hidden_dim)
        self.central_mixing_embed_dim = int(central_mixing_embed_dim)
        self.central_action_embed = int(central_action_embed)
        super().__init__(observation_space, action_space, lr_schedule, **kwargs)

    def _build_extra_networks(self) -> None:
        self.central_agent = build_agent(
            self.agent_kind, self.input_dim, self.n_actions * self.central_action_embed, hidden_size=self.central_rnn_hidden_dim
        )
        self.central_mixer = CentralQMixer(self.n_agents, self.state_dim, self.central_mixing_embed_dim, self.central_action_embed)
        self.target_central_agent = copy.deepcopy(self.central_agent).requires_grad_(False)
        self.target_central_mixer = copy.deepcopy(self.central_mixer).requires_grad_(False)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            central_rnn_hidden_dim=self.central_rnn_hidden_dim,
            central_mixing_embed_dim=self.central_mixing_embed_dim,
            central_action_embed=self.central_action_embed,
        )
        return data

    def trainable_parameters(self) -> list[torch.nn.Parameter]:
        """QMIX agent + mixer, then central agent + central mixer."""
        return [*super().trainable_parameters(), *self.central_agent.parameters(), *self.central_mixer.parameters()]

    def update_target(self) -> None:
        """Hard copy of all four networks."""
        super().update_target()
        self.target_central_agent.load_state_dict(self.central_agent.state_dict())
        self.target_central_mixer.load_state_dict(self.central_mixer.state_dict())

    def set_training_mode(self, mode: bool) -> None:
        if getattr(self, "_mode", None) == mode:
            return
        super().set_training_mode(mode)
        self.target_central_agent.train(False)
        self.target_central_mixer.train(False)

    def central_unroll(self, obs: torch.Tensor, actions: torch.Tensor, target: bool = False) -> torch.Tensor:
        """Central utilities ``[B, T+1, N, A]`` (``central_action_embed = 1``; else ``[B, T+1, N, A, c]``)."""
        B, T1 = obs.shape[0], obs.shape[1]
        x = self.sequence_inputs(obs, actions)
        net = self.target_central_agent if target else self.central_agent
        q = net.unroll(x)  # [B·N, T+1, A·c]
        q = q.view(B, self.n_agents, T1, self.n_actions, self.central_action_embed).permute(0, 2, 1, 3, 4)
        return q.squeeze(-1) if self.central_action_embed == 1 else q

    def central_mix(self, chosen_qs: torch.Tensor, states: torch.Tensor, target: bool = False) -> torch.Tensor:
        """``Q̂* [B, T]`` from central utilities at the given actions ``[B, T, N(, c)]``."""
        return (self.target_central_mixer if target else self.central_mixer)(chosen_qs, states)


class MlpWeightedQMIXPolicy(WeightedQMIXPolicy):
    """``WeightedQMIXPolicy`` with feed-forward agents (QMIX and central)."""

    default_agent = "mlp"
