"""``ActorCriticMixingPolicy``: shared actor (logits) + centralised critic + its target + two optimisers.

The actor is the agent network of docs/reference/algorithms.md §2.2 with one logit per action; the critic is a
name of :data:`baselines.networks.critics.CRITICS` (RIIT's monotonic mixing critic so far). The
actor optimiser is ``policy.optimizer`` (SB3's name, stepped by the learning-rate schedule) and
the critic's is ``policy.critic_optimizer``; both are saved (docs/reference/interfaces.md §10.3.8).

Continuous actions (a joint ``Box(n_agents, d)`` action space; RIIT only): the actor is
deterministic, FACMAC-style. Its ``d`` outputs ``z`` are squashed into the action bounds,
``μ = mid + half · tanh(z)`` (``mid``/``half`` the centre and half-width of the Box), and the critic
reads ``μ`` (actor update) or the stored actions (critic update). The behaviour action adds
Gaussian noise of standard deviation ``act_noise · half`` and is then clamped to the bounds in the
policy, explicitly, so the stored action is exactly the one the env executes (and the env's
default refusal of out-of-range actions, ``clip_actions=False``, stays on as the check). Test
actions are ``μ``.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import torch
from gymnasium import spaces

from baselines.common.exploration import epsilon_mixed_probs, gumbel_max_sample, masked_argmax, masked_softmax
from baselines.networks.agents import build_agent
from baselines.networks.critics import build_critic
from baselines.policies.base import MultiAgentPolicy

#: behaviour policies: ``"categorical"`` samples π (LICA, RIIT); ``"epsilon_multinomial"`` samples the ε-mixed π (VMIX, DOP)
ACTION_SELECTORS = ("categorical", "epsilon_multinomial")


class ActorCriticMixingPolicy(MultiAgentPolicy):
    """Decentralised stochastic actors ``π_i(·|τ^i)`` and a centralised critic ``Q(s, p^1..p^n)``.

    Args:
        critic: critic name (``"riit"``).
        critic_kwargs: the critic's keyword arguments (``critic_hidden_dim``, ``monotonic``, ...).
        critic_lr: critic learning rate (constant).
        critic_optimizer_kwargs: keyword arguments of the critic optimiser (default: the actor's).
        action_selector: one of :data:`ACTION_SELECTORS` (discrete actions).
        act_noise: continuous actions: exploration noise std as a fraction of the half-width (0.1).
        (others): see :class:`MultiAgentPolicy` (``optimizer`` names both optimisers' class).
    """

    default_agent = "rnn"

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Any,
        *,
        critic: str = "riit",
        critic_kwargs: dict[str, Any] | None = None,
        critic_lr: float = 1e-3,
        critic_optimizer_kwargs: dict[str, Any] | None = None,
        action_selector: str = "categorical",
        act_noise: float = 0.1,
        agent: str | None = None,
        **kwargs: Any,
    ) -> None:
        super().__init__(observation_space, action_space, lr_schedule, agent=agent or self.default_agent, **kwargs)
        if action_selector not in ACTION_SELECTORS:
            raise ValueError(f"action_selector must be one of {ACTION_SELECTORS}, got {action_selector!r}")
        if not float(act_noise) >= 0.0:
            raise ValueError(f"act_noise must be a float >= 0 (the exploration noise std over the half-width), got {act_noise!r}")
        self.act_noise = float(act_noise)
        if not self.discrete_actions:
            low, high = np.asarray(action_space.low, np.float64), np.asarray(action_space.high, np.float64)
            if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high)) and np.all(high > low)):
                raise ValueError(
                    f"continuous actions need finite bounds with high > low for the squashed actor, got low {low.tolist()} "
                    f"and high {high.tolist()}"
                )
            self.register_buffer("_action_low", torch.as_tensor(low, dtype=torch.float32), persistent=False)
            self.register_buffer("_action_high", torch.as_tensor(high, dtype=torch.float32), persistent=False)
            self.register_buffer("_action_mid", torch.as_tensor((high + low) / 2, dtype=torch.float32), persistent=False)
            self.register_buffer("_action_half", torch.as_tensor((high - low) / 2, dtype=torch.float32), persistent=False)
        self.critic_name = critic
        self.critic_kwargs = dict(critic_kwargs or {})
        self.critic_lr = float(critic_lr)
        self.critic_optimizer_kwargs = dict(self.optimizer_kwargs if critic_optimizer_kwargs is None else critic_optimizer_kwargs)
        self.action_selector = action_selector
        #: actor outputs: the logits (or the d pre-squash continuous outputs), then (VMIX) extra heads such as the per-agent value
        self.actor_outputs = self.action_dim + self.extra_actor_outputs
        self.actor = build_agent(
            self.agent_kind,
            self.input_dim,
            self.actor_outputs,
            hidden_size=self.hidden_size,
            use_layer_norm=self.use_layer_norm,
            use_orthogonal=self.use_orthogonal,
            gain=self.gain,
        )
        self.critic = build_critic(critic, self.n_agents, self.obs_dim, self.action_dim, self.state_dim, **self.critic_kwargs)
        self.target_critic = copy.deepcopy(self.critic).requires_grad_(False)
        self._build_optimizers(lr_schedule)

    #: actor outputs beyond the logits (VMIX: 1, the value head)
    extra_actor_outputs = 0

    def _build_optimizers(self, lr_schedule: Any) -> None:
        """``optimizer`` over the actor, ``critic_optimizer`` over the critic (VMIX: one over both)."""
        self.optimizer = self.optimizer_class(self.actor_parameters(), lr=lr_schedule(1), **self.optimizer_kwargs)
        self.critic_optimizer = self.optimizer_class(self.critic_parameters(), lr=self.critic_lr, **self.critic_optimizer_kwargs)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            critic=self.critic_name,
            critic_kwargs=self.critic_kwargs,
            critic_lr=self.critic_lr,
            critic_optimizer_kwargs=self.critic_optimizer_kwargs,
            action_selector=self.action_selector,
            act_noise=self.act_noise,
        )
        return data

    def actor_parameters(self) -> list[torch.nn.Parameter]:
        return list(self.actor.parameters())

    def critic_parameters(self) -> list[torch.nn.Parameter]:
        return list(self.critic.parameters())

    def update_target(self) -> None:
        """Hard copy critic -> target critic (the critic holds its mixer)."""
        self.target_critic.load_state_dict(self.critic.state_dict())

    def set_training_mode(self, mode: bool) -> None:
        if getattr(self, "_mode", None) == mode:
            return
        super().set_training_mode(mode)
        self.target_critic.train(False)
        self._mode = mode

    # ------------------------------------------------------------------------------ acting
    def act(
        self, obs: np.ndarray, last_actions: np.ndarray, avail: np.ndarray, hidden: torch.Tensor, epsilon: float, deterministic: bool
    ) -> tuple[np.ndarray, torch.Tensor]:
        """Sampled (or, with ``deterministic``, argmax) available actions ``[E, N]``, one batched forward.

        Continuous actions: ``[E, N, d]`` float32, ``μ`` plus clamped Gaussian noise (``μ`` with ``deterministic``).
        """
        with torch.no_grad():
            dev = self.device
            obs_t = torch.as_tensor(obs, dtype=torch.float32, device=dev)
            E = obs_t.shape[0]
            x = self.step_inputs(obs_t, self.last_action_tensor(last_actions))
            out, hidden = self.actor.step(x, hidden)
            if not self.discrete_actions:
                mu = self.squash(out[:, : self.action_dim].view(E, self.n_agents, self.action_dim))
                if deterministic or self.act_noise == 0.0:
                    return mu.cpu().numpy(), hidden
                noisy = mu + torch.randn_like(mu) * (self.act_noise * self._action_half)
                return torch.clamp(noisy, self._action_low, self._action_high).cpu().numpy(), hidden
            logits = out[:, : self.n_actions]
            avail_t = torch.as_tensor(np.asarray(avail), device=dev).reshape(E * self.n_agents, self.n_actions)
            if deterministic:
                actions = masked_argmax(logits, avail_t)
            elif self.action_selector == "categorical":
                actions = gumbel_max_sample(logits, avail_t)
            else:
                probs = epsilon_mixed_probs(masked_softmax(logits, avail_t), avail_t, epsilon)
                actions = torch.multinomial(probs, 1).squeeze(-1)
        return actions.view(E, self.n_agents).cpu().numpy(), hidden

    # ------------------------------------------------------------------------------ training
    def unroll_outputs(self, obs: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        """All actor outputs ``[B, T+1, N, A + extra]`` over a padded batch from a zero hidden state."""
        B, T1 = obs.shape[0], obs.shape[1]
        out = self.actor.unroll(self.sequence_inputs(obs, actions))  # [B·N, T+1, A + extra]
        return out.view(B, self.n_agents, T1, self.actor_outputs).permute(0, 2, 1, 3)

    def squash(self, z: torch.Tensor) -> torch.Tensor:
        """Continuous actions: ``μ = mid + half · tanh(z)`` for ``z [..., N, d]``, inside the bounds (clamped against rounding)."""
        mu = self._action_mid + self._action_half * torch.tanh(z)
        return torch.clamp(mu, self._action_low, self._action_high)

    def unroll_actions(self, obs: torch.Tensor, actions: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Continuous actions: the deterministic actions ``μ [B, T+1, N, d]`` and the pre-squash outputs ``z``."""
        z = self.unroll_outputs(obs, actions)[..., : self.action_dim]
        return self.squash(z), z

    def unroll_logits(self, obs: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        """Actor logits ``[B, T+1, N, A]`` over a padded batch from a zero hidden state."""
        return self.unroll_outputs(obs, actions)[..., : self.n_actions]

    def action_probs(self, obs: torch.Tensor, actions: torch.Tensor, avail: torch.Tensor) -> torch.Tensor:
        """``π [B, T+1, N, A]``: softmax of masked logits, unavailable actions exactly 0."""
        return masked_softmax(self.unroll_logits(obs, actions), avail)

    def critic_value(self, obs: torch.Tensor, states: torch.Tensor, action_vecs: torch.Tensor, target: bool = False) -> torch.Tensor:
        """``Q [...]`` of the online (or target) critic on per-agent action vectors ``[..., N, A]`` (or continuous ``[..., N, d]``)."""
        return (self.target_critic if target else self.critic)(obs, states, action_vecs)


class MlpActorCriticMixingPolicy(ActorCriticMixingPolicy):
    """``ActorCriticMixingPolicy`` with the feed-forward actor."""

    default_agent = "mlp"


class ValueMixingActorPolicy(ActorCriticMixingPolicy):
    """VMIX's policy (docs/reference/algorithms.md §2.2, §4.10, §5.7): each agent's GRU has a logit head and a value head.

    The actor's last layer has ``A + 1`` outputs: ``Linear(H, A)`` (logits) and ``Linear(H, 1)``
    (``V_i``) stacked into one layer (the same parameters and initialisation as two heads). The
    "critic" is the value mixer ``V_tot = QMixer(s, [V_i]_i)``; one optimiser (``policy.optimizer``)
    steps the agents and the mixer together, and there is no target network (``target_critic``
    exists but is never used).
    """

    extra_actor_outputs = 1

    def _build_optimizers(self, lr_schedule: Any) -> None:
        self.optimizer = self.optimizer_class(
            self.actor_parameters() + self.critic_parameters(), lr=lr_schedule(1), **self.optimizer_kwargs
        )
        self.critic_optimizer = None

    def unroll_logits_values(self, obs: torch.Tensor, actions: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Logits ``[B, T+1, N, A]`` and per-agent values ``V_i [B, T+1, N]``."""
        out = self.unroll_outputs(obs, actions)
        return out[..., : self.n_actions], out[..., self.n_actions]

    def mix_values(self, values: torch.Tensor, states: torch.Tensor) -> torch.Tensor:
        """``V_tot [...]`` from ``V_i [..., N]`` and ``states [..., S]``."""
        return self.critic(values, states)


class MlpValueMixingActorPolicy(ValueMixingActorPolicy):
    """VMIX's policy with the feed-forward agent."""

    default_agent = "mlp"
