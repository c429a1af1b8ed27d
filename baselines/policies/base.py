"""``MultiAgentPolicy``: the common parent of the value-mixing and actor-critic-mixing policies.

It owns what every decentralised policy of the library shares: the agent input
``x_t^i = [o_t^i, onehot(u_{t-1}^i), onehot(i)]`` (docs/reference/algorithms.md §2.1), the recurrent ``predict``
contract of docs/reference/interfaces.md §10.5, and the policy-only save/load (SB3's, without pickles) through
``_get_constructor_parameters``.

With a continuous joint action space ``Box(n_agents, d)`` (RIIT only) the last action enters the
agent input as the raw action vector ``u_{t-1}^i ∈ R^d`` instead of a one-hot (zeros at t = 0),
and ``predict``'s recurrent state carries ``a_prev`` as ``(E·N, d)`` floats.
"""

from __future__ import annotations

import json
import pickle
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy

from baselines.common.files import atomic_path
from baselines.common.model_files import build_space, check_finite, describe_space

#: marks a space described as plain data in a policy file's settings
SPACE_KEY = "__space__"

OPTIMIZERS: dict[str, type[torch.optim.Optimizer]] = {"adam": torch.optim.Adam, "rmsprop": torch.optim.RMSprop}


def optimizer_class_from_name(name: str) -> type[torch.optim.Optimizer]:
    """``"adam"`` or ``"rmsprop"`` -> the torch optimiser class."""
    key = str(name).lower()
    if key not in OPTIMIZERS:
        raise ValueError(f"optimizer must be one of {sorted(OPTIMIZERS)}, got {name!r}")
    return OPTIMIZERS[key]


class MultiAgentPolicy(BasePolicy):
    """Decentralised agents with parameter sharing behind SB3's ``BasePolicy``.

    Args:
        observation_space: joint observation space ``Box(n_agents, O)``.
        action_space: joint action space ``MultiDiscrete([A] * n_agents)`` or, for continuous
            actions, ``Box(n_agents, d)`` with finite bounds.
        lr_schedule: SB3 learning-rate schedule (the initial value builds the optimiser).
        n_agents, state_dim, n_actions: task sizes.
        hidden_size: agent hidden size H (``rnn_hidden_dim``).
        obs_last_action / obs_agent_id: agent-input options (docs/reference/algorithms.md §2.1).
        agent: ``"rnn"`` (GRU) or ``"mlp"``.
        use_layer_norm, use_orthogonal, gain: agent options (QMIX family).
        optimizer: ``"adam"`` or ``"rmsprop"``; ``optimizer_kwargs`` go to its constructor.
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Any,
        *,
        n_agents: int,
        state_dim: int,
        n_actions: int,
        hidden_size: int = 64,
        obs_last_action: bool = True,
        obs_agent_id: bool = True,
        agent: str = "rnn",
        use_layer_norm: bool = False,
        use_orthogonal: bool = False,
        gain: float = 0.01,
        optimizer: str = "adam",
        optimizer_kwargs: dict[str, Any] | None = None,
    ) -> None:
        super().__init__(
            observation_space,
            action_space,
            optimizer_class=optimizer_class_from_name(optimizer),
            optimizer_kwargs=dict(optimizer_kwargs or {}),
        )
        self.lr_schedule = lr_schedule
        self.n_agents = int(n_agents)
        self.state_dim = int(state_dim)
        self.n_actions = int(n_actions)
        self.obs_dim = int(observation_space.shape[-1])
        self.hidden_size = int(hidden_size)
        self.obs_last_action = bool(obs_last_action)
        self.obs_agent_id = bool(obs_agent_id)
        self.agent_kind = agent
        self.use_layer_norm = bool(use_layer_norm)
        self.use_orthogonal = bool(use_orthogonal)
        self.gain = float(gain)
        self.optimizer_name = str(optimizer).lower()
        #: ε used by ``predict(deterministic=False)``; the algorithm keeps it current
        self.exploration_rate = 0.0
        #: False for a ``Box(n_agents, d)`` joint action space
        self.discrete_actions = not isinstance(action_space, spaces.Box)
        if self.discrete_actions:
            self.action_dim = self.n_actions
        else:
            if len(action_space.shape) != 2 or action_space.shape[0] != self.n_agents:
                raise ValueError(f"a continuous joint action space must be Box(n_agents={self.n_agents}, d), got {action_space}")
            #: length of one agent's action vector: A (one-hot) or d (continuous)
            self.action_dim = int(action_space.shape[1])
        self.input_dim = self.obs_dim + (self.action_dim if self.obs_last_action else 0) + (self.n_agents if self.obs_agent_id else 0)
        self.register_buffer("_agent_ids", torch.eye(self.n_agents), persistent=False)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            lr_schedule=self._dummy_schedule,
            n_agents=self.n_agents,
            state_dim=self.state_dim,
            n_actions=self.n_actions,
            hidden_size=self.hidden_size,
            obs_last_action=self.obs_last_action,
            obs_agent_id=self.obs_agent_id,
            agent=self.agent_kind,
            use_layer_norm=self.use_layer_norm,
            use_orthogonal=self.use_orthogonal,
            gain=self.gain,
            optimizer=self.optimizer_name,
            optimizer_kwargs=self.optimizer_kwargs,
        )
        data.pop("normalize_images", None)
        return data

    # ------------------------------------------------------------------------------ policy files
    def save(self, path: str | Path) -> None:
        """Save the policy alone: its weights and its constructor settings as JSON (no pickles).

        The file is a ``torch.save`` dict of tensors and one JSON string, written atomically;
        :meth:`load` reads it with ``torch.load(weights_only=True)``.
        """
        settings = {}
        for name, value in self._get_constructor_parameters().items():
            if name == "lr_schedule":
                continue  # a policy alone is not trained; load gives it a constant schedule
            settings[name] = {SPACE_KEY: describe_space(value)} if isinstance(value, spaces.Space) else value
        try:
            text = json.dumps({"policy_class": type(self).__name__, "settings": settings})
        except TypeError as error:
            raise ValueError(f"cannot save {type(self).__name__}: a constructor setting is not plain data ({error})") from error
        with atomic_path(path) as tmp:
            torch.save({"state_dict": self.state_dict(), "settings": text}, tmp)

    @classmethod
    def load(cls, path: str | Path, device: torch.device | str = "auto", trusted: bool = False) -> MultiAgentPolicy:  # type: ignore[override]
        """Load a policy written by :meth:`save`, without running code from the file.

        ``trusted=True`` also reads a file written by SB3's own ``BasePolicy.save`` (pickled
        spaces and schedules), which unpickles it: only for files you trust.
        """
        from stable_baselines3.common.utils import get_device

        device = get_device(device)
        try:
            saved = torch.load(path, map_location=device, weights_only=True)
        except pickle.UnpicklingError as error:
            if not zipfile.is_zipfile(path):  # torch.save writes a zip; anything else is not a policy file
                raise ValueError(f"{path}: not a policy file (not a torch.save archive)") from None
            if not trusted:
                raise ValueError(
                    f"{path}: the policy file holds pickled objects (written by SB3's BasePolicy.save or tampered with); "
                    f"refused. Pass trusted=True to unpickle a file you trust ({str(error).splitlines()[0]})"
                ) from None
            saved = torch.load(path, map_location=device, weights_only=False)
            policy = cls(**saved["data"])
        else:
            if not isinstance(saved, dict) or set(saved) != {"state_dict", "settings"}:
                raise ValueError(f"{path}: not a depp-marl policy file (expected the weights and the settings)")
            description = json.loads(saved["settings"])
            if description.get("policy_class") != cls.__name__:
                raise ValueError(f"{path}: the file holds a {description.get('policy_class')!r} policy, not a {cls.__name__}")
            settings = {
                name: build_space(value[SPACE_KEY]) if isinstance(value, dict) and SPACE_KEY in value else value
                for name, value in description["settings"].items()
            }
            initial_lr = 0.0
            policy = cls(**settings, lr_schedule=lambda _progress: initial_lr)
        check_finite(saved["state_dict"], str(path))
        policy.load_state_dict(saved["state_dict"])
        return policy.to(device)

    # ------------------------------------------------------------------------------ agent inputs
    def initial_last_actions(self, rows: int) -> np.ndarray:
        """The "no previous action" input of ``rows`` envs: ``[rows, N]`` of −1 (discrete) or ``[rows, N, d]`` zeros (continuous)."""
        if self.discrete_actions:
            return np.full((rows, self.n_agents), -1, dtype=np.int64)
        return np.zeros((rows, self.n_agents, self.action_dim), dtype=np.float32)

    def last_action_tensor(self, last_actions: np.ndarray) -> torch.Tensor:
        """``last_actions`` as the tensor :meth:`step_inputs` takes (int64 indices or float32 vectors)."""
        dtype = torch.int64 if self.discrete_actions else torch.float32
        return torch.as_tensor(np.asarray(last_actions), dtype=dtype, device=self.device)

    def step_inputs(self, obs: torch.Tensor, last_actions: torch.Tensor) -> torch.Tensor:
        """Acting inputs ``[E·N, in]`` from ``obs [E, N, O]`` and ``last_actions [E, N]`` (−1 = none).

        Continuous actions: ``last_actions [E, N, d]`` (zeros = none) enter the input as they are.
        """
        E, N = obs.shape[0], self.n_agents
        parts = [obs]
        if self.obs_last_action and not self.discrete_actions:
            parts.append(last_actions.to(obs.dtype).reshape(E, N, self.action_dim))
        elif self.obs_last_action:
            onehot = torch.zeros(E, N, self.n_actions, device=obs.device)
            valid = last_actions >= 0
            onehot.scatter_(2, last_actions.clamp(min=0).unsqueeze(-1), valid.unsqueeze(-1).float())
            parts.append(onehot)
        if self.obs_agent_id:
            parts.append(self._agent_ids.unsqueeze(0).expand(E, N, N))
        return torch.cat(parts, dim=-1).reshape(E * N, self.input_dim)

    def sequence_inputs(self, obs: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        """Training inputs ``[B·N, T+1, in]`` from stored ``obs [B, T+1, N, O]`` and ``actions [B, T+1, N]`` (or ``[B, T+1, N, d]``)."""
        B, T1, N = obs.shape[0], obs.shape[1], self.n_agents
        parts = [obs]
        if self.obs_last_action and not self.discrete_actions:
            last = torch.zeros(B, T1, N, self.action_dim, device=obs.device, dtype=obs.dtype)
            last[:, 1:] = actions[:, :-1]
            parts.append(last)
        elif self.obs_last_action:
            onehot = torch.zeros(B, T1, N, self.n_actions, device=obs.device)
            onehot[:, 1:].scatter_(3, actions[:, :-1].unsqueeze(-1), 1.0)
            parts.append(onehot)
        if self.obs_agent_id:
            parts.append(self._agent_ids.view(1, 1, N, N).expand(B, T1, N, N))
        x = torch.cat(parts, dim=-1)  # [B, T+1, N, in]
        return x.permute(0, 2, 1, 3).reshape(B * N, T1, self.input_dim)

    def init_hidden(self, rows: int) -> torch.Tensor:
        """Zero hidden states for ``rows`` agent rows (``[rows, H]``)."""
        return torch.zeros(rows, self.hidden_size, device=self.device)

    # ------------------------------------------------------------------------------ acting
    def act(
        self, obs: np.ndarray, last_actions: np.ndarray, avail: np.ndarray, hidden: torch.Tensor, epsilon: float, deterministic: bool
    ) -> tuple[np.ndarray, torch.Tensor]:
        """Behaviour actions ``[E, N]`` (int64 numpy; ``[E, N, d]`` float32 when continuous) and the new hidden state ``[E·N, H]``."""
        raise NotImplementedError

    def _predict(self, observation: torch.Tensor, deterministic: bool = False) -> torch.Tensor:
        obs = observation.reshape(-1, self.n_agents, self.obs_dim)
        E = obs.shape[0]
        avail = np.ones((E, self.n_agents, self.n_actions), dtype=bool)
        actions, _ = self.act(
            obs.cpu().numpy(),
            self.initial_last_actions(E),
            avail,
            self.init_hidden(E * self.n_agents),
            self.exploration_rate,
            deterministic,
        )
        return torch.as_tensor(actions)

    def predict(  # type: ignore[override]
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, np.ndarray] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
        action_masks: np.ndarray | None = None,
    ) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
        """Recurrent predict (docs/reference/interfaces.md §10.5): ``(actions, (h [1, E·N, H], a_prev [E·N]))``.

        ``observation`` is ``(n_agents, O)`` or ``(n_envs, n_agents, O)`` (or a Dict with
        ``"observation"`` / ``"action_mask"``); ``action_masks`` is ``(…, n_agents, A)``; unavailable
        actions are never returned. ``deterministic=False`` is ε-greedy at ``exploration_rate``.
        Continuous actions: actions ``(…, n_agents, d)`` within the action space's bounds,
        ``a_prev`` is ``(E·N, d)``, and ``action_masks`` must be None (there is nothing to mask).
        """
        if isinstance(observation, dict):
            if action_masks is None:
                action_masks = observation.get("action_mask")
            observation = observation["observation"]
        obs = np.asarray(observation, dtype=np.float32)
        N, O, A = self.n_agents, self.obs_dim, self.n_actions
        single = obs.ndim == 2
        if single:
            obs = obs[None]
        if obs.ndim != 3 or obs.shape[1:] != (N, O):
            raise ValueError(f"predict: observation must have shape ({N}, {O}) or (n_envs, {N}, {O}), got {np.shape(observation)}")
        E = obs.shape[0]
        if not self.discrete_actions and action_masks is not None:
            raise ValueError(
                f"predict: action_masks must be None for continuous actions (Box of shape {self.action_space.shape}), got an array"
            )
        if action_masks is None:
            masks = np.ones((E, N, A), dtype=bool)
        else:
            masks = np.asarray(action_masks).astype(bool).reshape(E, N, A) if np.size(action_masks) == E * N * A else None
            if masks is None:
                raise ValueError(f"predict: action_masks must have shape ({N}, {A}) or ({E}, {N}, {A}), got {np.shape(action_masks)}")
            if not masks.any(axis=-1).all():
                raise ValueError("predict: every agent needs at least one available action in action_masks")
        a_shape = (E * N,) if self.discrete_actions else (E * N, self.action_dim)
        a_dtype = np.int64 if self.discrete_actions else np.float32
        if state is None:
            h = np.zeros((1, E * N, self.hidden_size), dtype=np.float32)
            a_prev = self.initial_last_actions(E).reshape(a_shape)
        else:
            h, a_prev = np.array(state[0], dtype=np.float32, copy=True), np.array(state[1], dtype=a_dtype, copy=True)
            if h.shape != (1, E * N, self.hidden_size) or a_prev.shape != a_shape:
                raise ValueError(
                    f"predict: state must be (h (1, {E * N}, {self.hidden_size}), a_prev {a_shape}), got {h.shape}, {a_prev.shape}"
                )
        if episode_start is not None:
            starts = np.asarray(episode_start, dtype=bool).reshape(E)
            rows = np.repeat(starts, N)
            h[:, rows] = 0.0
            a_prev[rows] = self.initial_last_actions(1).reshape(-1)[0]
        self.set_training_mode(False)
        hidden = torch.as_tensor(h[0], device=self.device)
        actions, new_hidden = self.act(obs, a_prev.reshape(E, N, *a_shape[1:]), masks, hidden, self.exploration_rate, deterministic)
        new_state = (new_hidden.detach().cpu().numpy()[None].astype(np.float32), actions.reshape(a_shape).astype(a_dtype))
        return (actions[0] if single else actions), new_state
