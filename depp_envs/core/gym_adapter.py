"""Gymnasium views of one copy of a batched task: the joint-action env and the epymarl mode.

- :class:`JointActionEnv` (docs/reference/interfaces.md §6): the whole team as one ``gymnasium.Env`` with a
  ``Box(n_agents, O)`` observation and a ``MultiDiscrete`` (or stacked ``Box``) action, for SB3
  and any single-agent Gymnasium tool.
- :class:`GymmaEnv` (docs/reference/interfaces.md §7): what epymarl's ``gymma`` wrapper expects: ``Tuple`` spaces,
  ``n_agents``, a scalar team reward, a single ``truncated`` bool and numeric-only infos with
  ``episode_limit``.

Both are the entry point of every Gymnasium id, through :func:`make_gym_env`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from depp_envs.core.batched import BatchedMultiAgentEnv, Step
from depp_envs.core.checks import check_seed
from depp_envs.core.parallel import build_single_copy
from depp_envs.core.render import CopyRenderer

GYM_APIS = ("joint", "gymma")


def _resolve_core(env: BatchedMultiAgentEnv | str, render_mode: str | None, env_kwargs: dict[str, Any]) -> BatchedMultiAgentEnv:
    if isinstance(env, BatchedMultiAgentEnv):
        if env_kwargs:
            raise ValueError(f"configuration keys {sorted(env_kwargs)} given with an already built env")
        if env.num_envs != 1 or env.autoreset:
            raise ValueError("the Gymnasium adapters need a single-copy env built with autoreset=False")
        return env
    if isinstance(env, str):
        from depp_envs.core.registration import task_spec

        spec = task_spec(env)
        kwargs = {**spec.kwargs, **env_kwargs}
        invalid_action = kwargs.pop("invalid_action", "noop")
        return build_single_copy(spec.entry_point, invalid_action=invalid_action, render_mode=render_mode, **kwargs)
    raise TypeError(f"env must be a BatchedMultiAgentEnv or a registered id, got {type(env).__name__}")


def joint_spaces(core: BatchedMultiAgentEnv) -> tuple[spaces.Box, spaces.Space]:
    """The joint view's spaces: ``Box(n_agents, O)`` observations and a ``MultiDiscrete`` (or stacked ``Box``) action."""
    n, obs = core.n_agents, core.observation_space
    observation = spaces.Box(np.tile(obs.low, (n, 1)), np.tile(obs.high, (n, 1)), dtype=np.float32)
    if core.discrete:
        return observation, spaces.MultiDiscrete([core.n_actions] * n)
    act = core.action_space
    return observation, spaces.Box(np.tile(act.low, (n, 1)), np.tile(act.high, (n, 1)), dtype=np.float32)


class _SingleCopyGymEnv(gym.Env):
    """Shared plumbing of the two Gymnasium adapters (one copy, no auto-reset)."""

    def __init__(self, env: BatchedMultiAgentEnv | str, render_mode: str | None = None, **env_kwargs: Any) -> None:
        self.core = _resolve_core(env, render_mode, env_kwargs)
        self.metadata = {**self.core.metadata}
        self.render_mode = render_mode if render_mode is not None else self.core.render_mode
        self.possible_agents = list(self.core.possible_agents)
        self.n_agents = self.core.n_agents
        self._last: Step | None = None
        self._renderer = CopyRenderer(self.core, self.metadata.get("name", "depp"), self.metadata.get("render_fps", 10))

    def _core_reset(self, seed: int | None, options: dict | None) -> Step:
        seed = check_seed(self.core.env_name, seed)  # Gymnasium's own seeding takes only Python ints
        super().reset(seed=seed)
        step = self.core.reset(seed=seed, options=options)
        self._last = step
        return step

    def render(self) -> np.ndarray | None:
        return self._renderer.render(self.render_mode)

    def close(self) -> None:
        self._renderer.close()


class JointActionEnv(_SingleCopyGymEnv):
    """The whole team as one Gymnasium env (docs/reference/interfaces.md §6).

    Args:
        env: a single-copy ``BatchedMultiAgentEnv`` (built with ``autoreset=False``) or a registered id.
        render_mode: ``None``, ``"human"`` or ``"rgb_array"``.
        **env_kwargs: configuration keys of the task when ``env`` is an id
            (``invalid_action`` defaults to ``"noop"``).

    The reward is the team reward (never a sum over agents); ``info`` holds ``state``,
    ``action_mask`` (discrete) and ``agent_infos``, all fresh objects on every call.
    """

    def __init__(self, env: BatchedMultiAgentEnv | str, render_mode: str | None = None, **env_kwargs: Any) -> None:
        super().__init__(env, render_mode=render_mode, **env_kwargs)
        self.observation_space, self.action_space = joint_spaces(self.core)
        self.state_space = self.core.state_space

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        step = self._core_reset(seed, options)
        return step.obs[0].copy(), self._info(step)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        arr = self.core.as_action_array(action)
        if self.core.discrete and arr.shape != (self.n_agents,):
            raise ValueError(f"{self.core.env_name}: joint action must have shape ({self.n_agents},), got {arr.shape}")
        step = self.core.step(arr[None])
        self._last = step
        if self.render_mode == "human":
            self.render()
        return step.obs[0].copy(), float(step.reward[0]), bool(step.terminated[0]), bool(step.truncated[0]), self._info(step)

    def action_masks(self) -> np.ndarray:
        """Per-agent masks concatenated, ``n_agents * n_actions`` bools (for sb3-contrib MaskablePPO)."""
        if self._last is None:
            raise RuntimeError("call reset() before action_masks()")
        return self._last.avail_actions[0].reshape(-1).copy()

    def _info(self, step: Step) -> dict[str, Any]:
        scalars = {k: np.asarray(v[0]).item() for k, v in step.info.items() if not k.startswith("final_") and np.ndim(v) == 1}
        info: dict[str, Any] = {"state": step.state[0].astype(np.float32, copy=True)}
        if self.core.discrete:
            info["action_mask"] = step.avail_actions[0].astype(np.int8)
        info["agent_infos"] = {a: {**scalars, "alive": bool(step.agent_alive[0, i])} for i, a in enumerate(self.possible_agents)}
        info.update(scalars)
        return info


class GymmaEnv(_SingleCopyGymEnv):
    """epymarl's ``gymma`` contract (docs/reference/interfaces.md §7): Tuple spaces and numeric-only infos.

    The reward is the team reward; with ``per_agent_reward`` it is a list with the team reward for
    every agent (what epymarl's ``common_reward=False`` expects: independent learners each get the
    team reward). The ids ``<namespace>-gymma/<name>`` and ``<namespace>-gymma-agents/<name>`` of
    every registered ``<namespace>/<name>`` select the two by themselves (docs/env_contract.md).

    Unavailable actions are executed as the task's fallback (epymarl passes no masks). Note: no
    ``state_size`` attribute, on purpose (epymarl would read it against its own state).
    """

    def __init__(
        self, env: BatchedMultiAgentEnv | str, render_mode: str | None = None, per_agent_reward: bool = False, **env_kwargs: Any
    ) -> None:
        super().__init__(env, render_mode=render_mode, **env_kwargs)
        core = self.core
        self.per_agent_reward = bool(per_agent_reward)
        if not core.discrete:
            raise ValueError(f"{core.env_name}: the gymma mode needs discrete actions (epymarl has no continuous ones)")
        self.observation_space = spaces.Tuple([core.observation_space] * core.n_agents)
        self.action_space = spaces.Tuple([core.action_space] * core.n_agents)

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[tuple, dict]:
        step = self._core_reset(seed, options)
        return self._obs(step), self._info(step)

    def step(self, actions: Sequence[int]) -> tuple[tuple, float, bool, bool, dict]:
        arr = self.core.as_action_array(actions)
        if arr.shape != (self.n_agents,):
            raise ValueError(f"{self.core.env_name}: expected {self.n_agents} actions (one per agent), got {actions!r}")
        step = self.core.step(arr.astype(np.int64, copy=False)[None] if arr.dtype.kind in "iu" else arr[None])
        self._last = step
        if self.render_mode == "human":
            self.render()
        reward = float(step.reward[0])
        rewards: float | list[float] = [reward] * self.n_agents if self.per_agent_reward else reward
        return self._obs(step), rewards, bool(step.terminated[0]), bool(step.truncated[0]), self._info(step)

    def _obs(self, step: Step) -> tuple:
        return tuple(step.obs[0, i].copy() for i in range(self.n_agents))

    def _info(self, step: Step) -> dict[str, float | int | bool]:
        info: dict[str, Any] = {
            k: np.asarray(v[0]).item()
            for k, v in step.info.items()
            if not k.startswith("final_") and np.ndim(v) == 1 and np.asarray(v).dtype.kind in "biuf"
        }
        info["episode_limit"] = bool(step.truncated[0])
        return info


def make_gym_env(
    *, batched_entry_point: str, api: str = "joint", render_mode: str | None = None, per_agent_reward: bool = False, **config: Any
) -> gym.Env:
    """Entry point of every registered Gymnasium id: ``api="joint"`` (default) or ``"gymma"`` (``per_agent_reward``: gymma only)."""
    if api not in GYM_APIS:
        raise ValueError(f"api must be one of {GYM_APIS}, got {api!r}")
    if not isinstance(per_agent_reward, (bool, np.bool_)):
        raise ValueError(f"per_agent_reward must be True or False, got {per_agent_reward!r}")
    if per_agent_reward and api != "gymma":
        raise ValueError("per_agent_reward is a setting of the gymma mode (api='gymma')")
    invalid_action = config.pop("invalid_action", "noop")
    if api == "gymma" and config.get("action_mode") == "continuous":
        config["action_mode"] = "discrete"  # epymarl has no continuous actions (docs/reference/interfaces.md §7)
    core = build_single_copy(batched_entry_point, invalid_action=invalid_action, render_mode=render_mode, **config)
    if api == "gymma":
        return GymmaEnv(core, render_mode=render_mode, per_agent_reward=per_agent_reward)
    return JointActionEnv(core, render_mode=render_mode)
