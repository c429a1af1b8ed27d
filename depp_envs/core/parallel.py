"""PettingZoo ``ParallelEnv`` view of one copy of a :class:`BatchedMultiAgentEnv` (B = 1).

This is the only PettingZoo class of the package: every task is exposed through it, and the
versioned modules (``depp_envs.discrete_pp_v0`` ...) build their ``parallel_env`` / ``raw_env`` /
``env`` functions with :func:`make_env_functions`.
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Callable
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv
from pettingzoo.utils import wrappers
from pettingzoo.utils.conversions import parallel_to_aec

from depp_envs.core.batched import BatchedMultiAgentEnv, Step
from depp_envs.core.render import CopyRenderer


def load_entry_point(entry_point: str | Callable[..., BatchedMultiAgentEnv]) -> Callable[..., BatchedMultiAgentEnv]:
    """Resolve ``"package.module:Class"`` (or a callable) to the batched env constructor."""
    if callable(entry_point):
        return entry_point
    module_name, _, attr = entry_point.partition(":")
    if not attr:
        raise ValueError(f"entry point must look like 'package.module:Class', got {entry_point!r}")
    return getattr(importlib.import_module(module_name), attr)


def construct_task(entry_point: str | Callable[..., BatchedMultiAgentEnv], **kwargs: Any) -> BatchedMultiAgentEnv:
    """Build a task, refusing configuration keys its constructor does not take with a ``ValueError``.

    ``reward_map`` is a configuration key of every task: the built task is wrapped in a
    :class:`~depp_envs.core.wrappers.RewardMap` (reward shaping, e.g. ``{-12: -0.5}``).
    """
    reward_map = kwargs.pop("reward_map", None)
    if reward_map is not None:
        from depp_envs.core.wrappers import apply_reward_map

        return apply_reward_map(construct_task(entry_point, **kwargs), reward_map)
    factory = load_entry_point(entry_point)
    try:
        signature = inspect.signature(factory)
    except (TypeError, ValueError):  # builtins or C callables: let the call itself complain
        return factory(**kwargs)
    params = signature.parameters.values()
    if not any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params):
        allowed = [p.name for p in params if p.kind in (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)]
        unknown = sorted(set(kwargs) - set(allowed))
        if unknown:
            name = getattr(factory, "env_name", getattr(factory, "__name__", str(entry_point)))
            raise ValueError(f"{name}: unknown configuration key(s) {unknown}; allowed keys: {', '.join(sorted(allowed))}")
    return factory(**kwargs)


def build_single_copy(
    entry_point: str | Callable[..., BatchedMultiAgentEnv], *, invalid_action: str = "noop", **config: Any
) -> BatchedMultiAgentEnv:
    """One copy of a task, without auto-reset, as the ecosystem adapters use it.

    The copy returns its own buffers (``copy_outputs`` off): the adapters copy what they hand out,
    so a second copy per step would be wasted.
    """
    core = construct_task(entry_point, num_envs=1, autoreset=False, invalid_action=invalid_action, **config)
    core.copy_outputs = False
    return core


class ParallelEnvAdapter(ParallelEnv):
    """A PettingZoo ParallelEnv over one copy of a batched task (docs/reference/interfaces.md §3).

    Args:
        env: a ``BatchedMultiAgentEnv`` with ``num_envs == 1`` built with ``autoreset=False``.
        action_mask_in_obs: observations become ``Dict(observation=Box, action_mask=Box(int8))``.

    Dead agents (``agent_alive`` False) leave ``agents`` on the step they die; agents that are merely
    frozen stay. Action masks are always in ``infos[agent]["action_mask"]`` (fresh ``int8`` arrays).
    """

    def __init__(self, env: BatchedMultiAgentEnv, action_mask_in_obs: bool = False) -> None:
        if env.num_envs != 1:
            raise ValueError(f"ParallelEnvAdapter needs a single-copy env, got num_envs={env.num_envs}")
        if env.autoreset:
            raise ValueError("ParallelEnvAdapter needs an env built with autoreset=False")
        if action_mask_in_obs and not env.discrete:
            raise ValueError(f"{env.env_name}: action_mask_in_obs=True needs a discrete action space")
        self.core = env
        self.metadata = {**env.metadata, "is_parallelizable": True}
        self.render_mode = env.render_mode
        self.possible_agents = list(env.possible_agents)
        self.agents: list[str] = []
        self.action_mask_in_obs = bool(action_mask_in_obs)
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        if self.action_mask_in_obs:
            mask_space = spaces.Box(0, 1, (env.n_actions,), np.int8)
            obs_space: spaces.Space = spaces.Dict({"observation": env.observation_space, "action_mask": mask_space})
        else:
            obs_space = env.observation_space
        self.observation_spaces = {a: obs_space for a in self.possible_agents}
        self.action_spaces = {a: env.action_space for a in self.possible_agents}
        self.state_space = env.state_space
        self._last: Step | None = None
        self._renderer = CopyRenderer(env, self.metadata.get("name", "depp"), self.metadata.get("render_fps", 10))

    # spaces are cached objects: the same one on every call
    def observation_space(self, agent: str) -> spaces.Space:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space:
        return self.action_spaces[agent]

    @property
    def unwrapped(self) -> ParallelEnvAdapter:
        return self

    @property
    def max_cycles(self) -> int:
        """Alias of the task's ``episode_limit``."""
        return self.core.episode_limit

    @max_cycles.setter
    def max_cycles(self, value: int) -> None:
        self.core.episode_limit = int(value)

    @property
    def num_agents(self) -> int:
        return len(self.agents)

    @property
    def max_num_agents(self) -> int:
        return len(self.possible_agents)

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        step = self.core.reset(seed=seed, options=options)
        self._last = step
        self.agents = [a for a, alive in zip(self.possible_agents, step.agent_alive[0]) if alive]
        return self._observations(step, self.agents), self._infos(step, self.agents)

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        if not self.agents:
            raise RuntimeError(f"{self.core.env_name}: step() called with no live agents; call reset()")
        assert self._last is not None
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"{self.core.env_name}: no action given for live agent(s) {missing}")
        core = self.core
        index = self._index
        if len(actions) != len(self.agents):  # actions for dead agents are ignored, unknown names are not
            unknown = [a for a in actions if a not in index]
            if unknown:
                raise ValueError(f"{core.env_name}: actions given for unknown agent(s) {unknown}; agents: {self.possible_agents}")
        if core.discrete:
            joint = self._last.avail_actions[0].argmax(axis=-1)  # dead agents: their no-op
            n_actions = core.n_actions
            for agent in self.agents:
                value = actions[agent]
                # plain in-range ints skip the array round trip
                fast = type(value) is int and 0 <= value < n_actions
                joint[index[agent]] = value if fast else _as_discrete_action(core, index[agent], value)
            joint = joint[None]
        else:
            joint = np.zeros((1, core.n_agents, *core.action_space.shape), dtype=np.float32)
            for agent in self.agents:
                value = core.as_action_array(actions[agent])
                if value.dtype.kind not in "fiu":
                    raise core.continuous_dtype_error(value.dtype, agent, actions[agent])
                if value.shape != core.action_space.shape:
                    raise ValueError(
                        f"{core.env_name}: action of agent {agent!r} must have shape {core.action_space.shape}, got {value.shape}"
                    )
                joint[0, index[agent]] = value
        step = core.step(joint)
        self._last = step
        live = self.agents
        terminated = bool(step.terminated[0])
        truncated = bool(step.truncated[0])
        rewards = dict.fromkeys(live, float(step.reward[0]))
        truncations = dict.fromkeys(live, truncated)
        alive = step.agent_alive[0].tolist()
        terminations = dict.fromkeys(live, True) if terminated else {a: not alive[index[a]] for a in live}
        observations = self._observations(step, live)
        infos = self._infos(step, live)
        if terminated or truncated:
            self.agents = []
        elif not all(alive):
            self.agents = [a for a in live if not terminations[a]]
        if self.render_mode == "human":
            self.render()
        return observations, rewards, terminations, truncations, infos

    def state(self) -> np.ndarray:
        if self._last is None:
            raise RuntimeError(f"{self.core.env_name}: call reset() before state()")
        return self._last.state[0].astype(np.float32, copy=True)

    def render(self) -> np.ndarray | None:
        return self._renderer.render(self.render_mode)

    def close(self) -> None:
        self._renderer.close()

    # ------------------------------------------------------------------ helpers
    def _observations(self, step: Step, agents: list[str]) -> dict[str, Any]:
        # one fresh [N, obs] array per call; each agent gets its row (no other agent's row, and the env
        # never writes into it again)
        obs = step.obs[0].copy()
        if self.action_mask_in_obs:
            masks = step.avail_actions[0].astype(np.int8)
            return {a: {"observation": obs[i], "action_mask": masks[i]} for a, i in self._agent_rows(agents)}
        if len(agents) == len(self.possible_agents):  # all alive: the rows in order
            return dict(zip(agents, obs))
        return {a: obs[i] for a, i in self._agent_rows(agents)}

    def _infos(self, step: Step, agents: list[str]) -> dict[str, dict]:
        # the core never auto-resets here, so there are no final_* entries; [B, ...] entries are per-agent data
        shared = {k: v.item(0) for k, v in step.info.items() if v.ndim == 1}
        if not self.core.discrete:
            return {a: dict(shared) for a in agents}
        masks = step.avail_actions[0].astype(np.int8)  # one fresh [N, A] array; each agent gets its row
        if len(agents) == len(self.possible_agents):
            return {a: {**shared, "action_mask": m} for a, m in zip(agents, masks)}
        return {a: {**shared, "action_mask": masks[i]} for a, i in self._agent_rows(agents)}

    def _agent_rows(self, agents: list[str]) -> list[tuple[str, int]]:
        index = self._index
        return [(a, index[a]) for a in agents]


def _as_discrete_action(core: BatchedMultiAgentEnv, agent: int, value: Any) -> int:
    """One agent's discrete action as an int in range, refused as the core refuses a batch."""
    if type(value) is int:
        if not 0 <= value < core.n_actions:
            raise core.action_out_of_range(value, agent, 0)
        return value
    arr = np.asarray(value)
    if arr.shape != ():
        raise ValueError(f"{core.env_name}: action of agent {core.possible_agents[agent]!r} must be an integer scalar, got {value!r}")
    if arr.dtype.kind not in "iu":
        raise core.discrete_dtype_error(arr.dtype, core.possible_agents[agent], value)
    action = int(arr)
    if not 0 <= action < core.n_actions:
        raise core.action_out_of_range(action, agent, 0)
    return action


def make_env_functions(
    entry_point: str, *, continuous: bool = False, fixed: dict[str, Any] | None = None
) -> tuple[Callable[..., ParallelEnvAdapter], Callable[..., Any], Callable[..., Any]]:
    """Build a versioned module's ``parallel_env``, ``raw_env`` and ``env`` for one task class.

    ``parallel_env(**kwargs)`` accepts the task's configuration keys plus ``render_mode``,
    ``max_cycles``, ``action_mask_in_obs`` and ``invalid_action`` (default ``"noop"``).
    """
    defaults = dict(fixed or {})

    def parallel_env(*, action_mask_in_obs: bool = False, invalid_action: str = "noop", **kwargs: Any) -> ParallelEnvAdapter:
        core = build_single_copy(entry_point, invalid_action=invalid_action, **{**defaults, **kwargs})
        return ParallelEnvAdapter(core, action_mask_in_obs=action_mask_in_obs)

    def raw_env(**kwargs: Any) -> Any:
        return parallel_to_aec(parallel_env(**kwargs))

    def env(**kwargs: Any) -> Any:
        aec = raw_env(**kwargs)
        aec = wrappers.ClipOutOfBoundsWrapper(aec) if continuous else wrappers.AssertOutOfBoundsWrapper(aec)
        return wrappers.OrderEnforcingWrapper(aec)

    parallel_env.__doc__ = f"PettingZoo ParallelEnv of {entry_point} (one copy)."
    raw_env.__doc__ = f"AEC env of {entry_point}: parallel_to_aec(parallel_env(**kwargs))."
    env.__doc__ = f"Wrapped AEC env of {entry_point}: bounds check + order enforcing."
    return parallel_env, raw_env, env
