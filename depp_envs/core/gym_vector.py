"""Gymnasium's vector API on the batched core: ``gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")``.

:class:`JointActionVectorEnv` is N copies of the joint-action view (:class:`~depp_envs.core.gym_adapter.JointActionEnv`)
stepped as one batch, with no per-copy Python loop. It follows Gymnasium 1.x's same-step autoreset
(``metadata["autoreset_mode"] = AutoresetMode.SAME_STEP``): when copy j ends, the step returns its
last reward, ``terminated`` / ``truncated`` flag and, in ``infos["final_obs"][j]`` (with
``infos["_final_obs"][j]`` True) and ``infos["final_info"]``, its last observation and info; the
observation returned for copy j is already the first one of its next episode. Copy j is the
task's copy j of a batch seeded ``seed``: a single env seeded ``seed + j`` for Predator-Prey and the
matrix games, so the vector env steps exactly as Gymnasium's ``SyncVectorEnv`` of N joint-action
envs in the same autoreset mode; spawn key j of ``seed`` for battles (the single battle built with
``env_index_offset=j``).

``infos`` holds, per key, a ``[N]`` array and the ``_key`` mask Gymnasium uses: the task's
statistics (``battle_won``, ``episode_return``, ...), ``state`` ``[N, S]`` and, for discrete
actions, ``action_mask`` ``[N, n_agents, n_actions]`` (int8).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from depp_envs.core.batched import BatchedMultiAgentEnv, Step
from depp_envs.core.checks import check_seed
from depp_envs.core.gym_adapter import joint_spaces
from depp_envs.core.parallel import construct_task


class JointActionVectorEnv(VectorEnv):
    """N joint-action copies of a task as one Gymnasium ``VectorEnv`` (see the module docstring).

    Args:
        num_envs: copies.
        batched_entry_point: ``"package.module:Class"`` of the task (set by the registration).
        render_mode: ``None`` or ``"rgb_array"`` (``render()`` returns one picture per copy).
        max_episode_steps: the episode limit (default: the task's).
        **config: configuration keys of the task (``invalid_action`` defaults to ``"noop"``).
    """

    def __init__(
        self,
        num_envs: int,
        *,
        batched_entry_point: str,
        render_mode: str | None = None,
        max_episode_steps: int | None = None,
        **config: Any,
    ) -> None:
        if not isinstance(num_envs, (int, np.integer)) or isinstance(num_envs, bool) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive int, got {num_envs!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode of the vector env must be None or 'rgb_array', got {render_mode!r}")
        config.setdefault("invalid_action", "noop")
        if max_episode_steps is not None:
            config["episode_limit"] = max_episode_steps
        self.core: BatchedMultiAgentEnv = construct_task(
            batched_entry_point, num_envs=int(num_envs), autoreset=True, render_mode=render_mode, **config
        )
        core = self.core
        core.copy_outputs = False  # what the vector env hands out it copies itself
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        self.metadata = {**core.metadata, "autoreset_mode": AutoresetMode.SAME_STEP}
        self.possible_agents = list(core.possible_agents)
        self.n_agents = core.n_agents
        self.single_observation_space, self.single_action_space = joint_spaces(core)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._all = np.ones(self.num_envs, dtype=bool)

    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every copy; copy j is seeded ``seed + j`` (a list must be ``[s, s + 1, ...]``)."""
        if isinstance(seed, (list, tuple)):
            if len(seed) != self.num_envs or any(s != seed[0] + j for j, s in enumerate(seed)):
                raise ValueError(f"seed as a list must be [s, s + 1, ..., s + {self.num_envs - 1}] (copy j is seeded s + j), got {seed!r}")
            seed = seed[0]
        seed = check_seed(self.core.env_name, seed)
        if seed is not None:
            self._np_random, self._np_random_seed = gym.utils.seeding.np_random(seed)
        step = self.core.reset(seed=seed, options=options)
        return step.obs.copy(), self._infos(step)

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every copy with ``actions`` of the batched action space's shape (same-step autoreset)."""
        core = self.core
        arr = core.as_action_array(actions)
        expected = self.action_space.shape
        if arr.shape != expected:
            raise ValueError(f"{core.env_name}: actions must have shape {expected}, got {arr.shape}")
        step = core.step(arr)
        ended = step.terminated | step.truncated
        infos = self._infos(step, ended)
        if ended.any():
            final_obs = np.full(self.num_envs, None, dtype=object)  # Gymnasium's layout: one array per ended copy
            last = step.info["final_obs"]
            for j in np.flatnonzero(ended):
                final_obs[j] = last[j].copy()
            infos["final_obs"], infos["_final_obs"] = final_obs, ended.copy()
            infos["final_info"] = self._final_infos(step, ended)
            infos["_final_info"] = ended.copy()
        return step.obs.copy(), step.reward.astype(np.float64), step.terminated.copy(), step.truncated.copy(), infos

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One ``H x W x 3`` picture per copy with ``render_mode="rgb_array"``."""
        if self.render_mode is None:
            gym.logger.warn("render() called with render_mode=None; nothing drawn")
            return None
        return tuple(self.core.render_rgb(j) for j in range(self.num_envs))

    def close_extras(self, **kwargs: Any) -> None:
        """Release the core."""
        self.core.close()

    # ------------------------------------------------------------------ infos
    def _infos(self, step: Step, ended: np.ndarray | None = None) -> dict[str, Any]:
        # a copy that ended this step is already in its next episode: its statistics are the reset's
        # zeros (the ended episode's are in final_info), its state and masks the new episode's
        infos: dict[str, Any] = {}
        for key, value in step.info.items():
            if not key.startswith("final_") and value.ndim == 1:
                infos[key] = value.copy() if ended is None or not ended.any() else np.where(ended, np.zeros_like(value), value)
                infos[f"_{key}"] = self._all.copy()
        infos["state"], infos["_state"] = step.state.astype(np.float32, copy=True), self._all.copy()
        if self.core.discrete:
            infos["action_mask"], infos["_action_mask"] = step.avail_actions.astype(np.int8), self._all.copy()
        return infos

    def _final_infos(self, step: Step, ended: np.ndarray) -> dict[str, Any]:
        """The ended copies' last info: the statistics of the step and their last state and masks."""
        final: dict[str, Any] = {}
        for key, value in step.info.items():
            if not key.startswith("final_") and value.ndim == 1:
                final[key] = np.where(ended, value, np.zeros_like(value))
                final[f"_{key}"] = ended
        final["state"] = np.where(ended[:, None], step.info["final_state"], 0).astype(np.float32)
        final["_state"] = ended
        if self.core.discrete:
            final["action_mask"] = np.where(ended[:, None, None], step.info["final_avail_actions"], 0).astype(np.int8)
            final["_action_mask"] = ended
        return final


def make_joint_vector_env(num_envs: int = 1, **kwargs: Any) -> JointActionVectorEnv:
    """Vector entry point of every registered Gymnasium id (``gym.make_vec(..., vectorization_mode="vector_entry_point")``)."""
    return JointActionVectorEnv(num_envs, **kwargs)
