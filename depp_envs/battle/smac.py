"""SMAC's ``MultiAgentEnv`` interface over one battle (docs/reference/battle.md §8.4): :class:`StarCraft2Env`."""

from __future__ import annotations

from typing import Any

import numpy as np

from depp_envs.battle.env import BattleEnv
from depp_envs.core.render import CopyRenderer


class StarCraft2Env:
    """SMAC's ``MultiAgentEnv`` interface over one battle (docs/reference/battle.md §8.4), for pymarl-style runners.

    ``StarCraft2Env(map_name="3m", **flags)`` accepts SMAC's constructor flags (and this project's
    extras, docs/reference/battle.md §7.9). ``reset()`` returns ``(obs list, state)``; ``step(actions)`` returns
    ``(reward, terminated, info)`` with ``terminated`` True on timeouts too, ``info`` holding
    ``battle_won``, ``dead_allies``, ``dead_enemies`` and, on timeouts, ``episode_limit``.
    Actions are integers; whole-number floats (``1.0``) are taken as SMAC's ``int(a)`` takes them,
    other floats are refused. Unavailable actions are executed as stop (alive) / no-op (dead) by default
    (``invalid_action="noop"``); ``invalid_action="raise"`` refuses them like SMAC's assertion.
    """

    def __init__(self, map_name: str | None = None, *, invalid_action: str = "noop", render_mode: str | None = None, **kwargs: Any) -> None:
        for key in ("num_envs", "autoreset"):
            if key in kwargs:
                raise ValueError(f"StarCraft2Env is a single battle without auto-reset; {key} cannot be set")
        self.core = BattleEnv(map_name, num_envs=1, autoreset=False, invalid_action=invalid_action, render_mode=render_mode, **kwargs)
        self.map_name = self.core.map_name
        self.n_agents = self.core.n_agents
        self.n_enemies = self.core.n_enemies
        self.n_actions = self.core.n_actions
        self.episode_limit = self.core.episode_limit
        self.max_reward = self.core.max_reward
        self._seed = kwargs.get("seed")
        self._episode_steps = 0
        self._last = None
        self._renderer = CopyRenderer(self.core, f"battle {self.map_name}", self.core.metadata["render_fps"])
        self._started = False
        self._stats = {"battles_won": 0, "battles_game": 0, "battles_draw": 0, "timeouts": 0, "restarts": 0}

    # SMAC's MultiAgentEnv methods
    def reset(self) -> tuple[list[np.ndarray], np.ndarray]:
        """Start a battle; returns (per-agent observations, state)."""
        seed = self._seed if not self._started else None
        self._started = True
        self._last = self.core.reset(seed=seed)
        self._episode_steps = 0
        return self.get_obs(), self.get_state()

    def step(self, actions: Any) -> tuple[float, bool, dict[str, Any]]:
        """Apply one action per agent; returns (reward, terminated, info) as SMAC does."""
        if self._last is None:
            raise RuntimeError("call reset() before step()")
        arr = self.core.as_action_array(actions).reshape(-1)
        if arr.dtype.kind == "f" and np.all(np.isfinite(arr)) and np.all(arr == np.rint(arr)):
            arr = arr.astype(np.int64)  # SMAC takes int(a): whole-number floats (1.0) are actions; 1.5 is refused by the core
        if arr.shape != (self.n_agents,):
            raise ValueError(f"battle: expected {self.n_agents} actions (one per agent), got {arr.shape[0]}")
        step = self.core.step(arr[None])
        self._last = step
        self._episode_steps += 1
        won = bool(step.info["battle_won"][0])
        info: dict[str, Any] = {
            "battle_won": won,
            "dead_allies": int(step.info["dead_allies"][0]),
            "dead_enemies": int(step.info["dead_enemies"][0]),
        }
        terminated = bool(step.terminated[0]) or bool(step.truncated[0])
        if terminated:
            self._stats["battles_game"] += 1
            self._stats["battles_won"] += int(won)
        if bool(step.truncated[0]):
            self._stats["battles_draw"] += 1
            self._stats["timeouts"] += 1
            if self.core.report_episode_limit or self.core.continuing_episode:
                info["episode_limit"] = True
        if self.core.render_mode == "human":
            self.render()
        return float(step.reward[0]), terminated, info

    def get_obs(self) -> list[np.ndarray]:
        """Per-agent observations (float32 arrays)."""
        return [self._step().obs[0, i].copy() for i in range(self.n_agents)]

    def get_obs_agent(self, agent_id: int) -> np.ndarray:
        """Observation of one agent."""
        return self._step().obs[0, self._agent(agent_id)].copy()

    def get_obs_size(self) -> int:
        """Length of one observation."""
        return self.core.obs_dim

    def get_state(self) -> np.ndarray:
        """The global state (float32)."""
        return self._step().state[0].copy()

    def get_state_size(self) -> int:
        """Length of the global state."""
        return self.core.state_dim

    def get_avail_actions(self) -> list[list[int]]:
        """Available-action masks of all agents (lists of 0/1)."""
        return [self.get_avail_agent_actions(i) for i in range(self.n_agents)]

    def get_avail_agent_actions(self, agent_id: int) -> list[int]:
        """Available-action mask of one agent (list of 0/1)."""
        return self._step().avail_actions[0, self._agent(agent_id)].astype(int).tolist()

    def get_total_actions(self) -> int:
        """Number of actions per agent (6 + n_enemies)."""
        return self.n_actions

    def get_env_info(self) -> dict[str, Any]:
        """state_shape, obs_shape, n_actions, n_agents, episode_limit."""
        return self.core.get_env_info()

    def get_stats(self) -> dict[str, float]:
        """battles_won, battles_game, battles_draw, win_rate, timeouts, restarts."""
        s = dict(self._stats)
        s["win_rate"] = s["battles_won"] / s["battles_game"] if s["battles_game"] else 0.0
        return s

    def seed(self, seed: int | None = None) -> int | None:
        """Set the root seed used by the next reset()."""
        if seed is not None:
            self._seed = seed
            self._started = False
        return self._seed

    def render(self, mode: str | None = None) -> np.ndarray | None:
        """``"rgb_array"`` returns the picture; ``"human"`` shows it in a pygame window."""
        return self._renderer.render(mode or self.core.render_mode or "human")

    def save_replay(self) -> None:
        """Accepted for SMAC compatibility; there is no SC2 replay."""

    def close(self) -> None:
        """Release the render window."""
        self._renderer.close()

    # helpers
    def _step(self):
        if self._last is None:
            raise RuntimeError("call reset() first")
        return self._last

    def _agent(self, agent_id: int) -> int:
        if not 0 <= int(agent_id) < self.n_agents:
            raise ValueError(f"agent_id must be in 0..{self.n_agents - 1}, got {agent_id}")
        return int(agent_id)
