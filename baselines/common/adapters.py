"""Turn any PettingZoo ``ParallelEnv`` into the batched contract (``BatchedMultiAgentEnv``).

Our own tasks are batched already; this adapter is for third-party environments such as mpe2's
``simple_spread``. It runs ``n`` independent copies (one ParallelEnv each) in a Python loop:

- observations are flattened and zero-padded to the largest agent observation; a Dict
  observation with ``"observation"`` / ``"action_mask"`` is unpacked;
- available actions come from ``infos[agent]["action_mask"]`` or the observation's mask, else
  every action of the agent's own ``Discrete(n_i)`` (padded actions of smaller agents are unavailable);
- an agent that leaves ``env.agents`` before the episode ends is dead: zero observation, only
  action 0 available, its actions are not sent;
- the team reward is the mean (``team_reward="mean"``) or sum of the agents' rewards;
- the state is ``env.state()`` when the env defines a ``state_space``, else the concatenated
  padded observations;
- the episode ends when no agent is left; it is a truncation if any agent reported
  ``truncation`` (or the adapter's ``episode_limit`` is reached), else a termination.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces

from depp_envs.core.batched import BatchedMultiAgentEnv


def _obs_part(space: spaces.Space) -> spaces.Space:
    if isinstance(space, spaces.Dict) and "observation" in space.spaces:
        return space.spaces["observation"]
    return space


def _flat_box(space: spaces.Space, agent: str) -> spaces.Box:
    space = _obs_part(space)
    if not isinstance(space, spaces.Box):
        raise TypeError(
            f"PettingZoo adapter: agent {agent!r} has observation space {space}; only Box (or Dict with a Box 'observation') is supported"
        )
    return space


class PettingZooBatchedEnv(BatchedMultiAgentEnv):
    """``n`` copies of a PettingZoo ParallelEnv behind the batched contract.

    Args:
        env_fns: zero-argument factories, one per copy (or ParallelEnv instances).
        team_reward: ``"mean"`` (default) or ``"sum"`` of the per-agent rewards.
        episode_limit: the time limit; by default the env's ``max_cycles`` when it has one, else 10,000.
        invalid_action, copy_outputs: see ``BatchedMultiAgentEnv``.
    """

    env_name = "pettingzoo_adapter"

    def __init__(
        self,
        env_fns: Sequence[Callable[[], Any] | Any],
        *,
        team_reward: str = "mean",
        episode_limit: int | None = None,
        invalid_action: str = "raise",
        copy_outputs: bool = True,
    ) -> None:
        if not env_fns:
            raise ValueError("PettingZoo adapter: give at least one env or factory")
        if team_reward not in ("mean", "sum"):
            raise ValueError(f"team_reward must be 'mean' or 'sum', got {team_reward!r}")
        self.envs = [fn() if callable(fn) and not hasattr(fn, "possible_agents") else fn for fn in env_fns]
        first = self.envs[0]
        for env in self.envs:
            if not hasattr(env, "possible_agents") or not hasattr(env, "step") or not callable(getattr(env, "observation_space", None)):
                raise TypeError(f"PettingZoo adapter: expected a pettingzoo ParallelEnv, got {type(env).__name__}")
        agents = list(first.possible_agents)
        self.team_reward = team_reward
        boxes = [_flat_box(first.observation_space(a), a) for a in agents]
        sizes = [int(np.prod(b.shape)) for b in boxes]
        O = max(sizes)
        low = np.zeros(O, dtype=np.float32)
        high = np.zeros(O, dtype=np.float32)
        for b, k in zip(boxes, sizes):
            low[:k] = np.minimum(low[:k], np.asarray(b.low, dtype=np.float32).reshape(-1))
            high[:k] = np.maximum(high[:k], np.asarray(b.high, dtype=np.float32).reshape(-1))
        self._obs_sizes = sizes
        act = [first.action_space(a) for a in agents]
        if all(isinstance(a, spaces.Discrete) for a in act):
            self._action_counts = [int(a.n) for a in act]
            action_space: spaces.Space = spaces.Discrete(max(self._action_counts))
        elif all(isinstance(a, spaces.Box) for a in act) and len({a.shape for a in act}) == 1:
            self._action_counts = []
            action_space = act[0]
        else:
            raise TypeError(f"PettingZoo adapter: agents need all-Discrete or equal Box action spaces, got {act}")
        state_space = getattr(first, "state_space", None)
        self._has_state = isinstance(state_space, spaces.Box) and hasattr(first, "state")
        if self._has_state:
            state_box = spaces.Box(-np.inf, np.inf, (int(np.prod(state_space.shape)),), np.float32)
        else:
            state_box = spaces.Box(np.tile(low, len(agents)), np.tile(high, len(agents)), (O * len(agents),), np.float32)
        if episode_limit is None:
            episode_limit = getattr(first, "max_cycles", None) or getattr(getattr(first, "unwrapped", first), "max_cycles", None) or 10_000
        super().__init__(
            num_envs=len(self.envs),
            possible_agents=agents,
            observation_space=spaces.Box(low, high, (O,), np.float32),
            action_space=action_space,
            state_space=state_box,
            episode_limit=int(episode_limit),
            invalid_action=invalid_action,
            copy_outputs=copy_outputs,
        )
        self._index = {a: i for i, a in enumerate(agents)}
        self._cur_obs: list[dict] = [{} for _ in self.envs]
        self._cur_info: list[dict] = [{} for _ in self.envs]
        self._live: list[list[str]] = [[] for _ in self.envs]

    # ---------------------------------------------------------------------------- hooks
    def _reset_copies(self, copies: np.ndarray, options: dict[str, Any] | None) -> None:
        seeds = (self.reset_random.uniform_for(copies, 1)[:, 0] * 2**31).astype(np.int64)
        for c, s in zip(copies.tolist(), seeds.tolist()):
            obs, infos = self.envs[c].reset(seed=int(s), options=options)
            self._cur_obs[c], self._cur_info[c] = obs, infos
            self._live[c] = list(self.envs[c].agents)

    def _step_copies(self, actions: np.ndarray, invalid: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict]:
        B = self.num_envs
        reward = np.zeros(B)
        terminated = np.zeros(B, dtype=bool)
        for c, env in enumerate(self.envs):
            live = self._live[c]
            if self.discrete:
                joint = {a: int(actions[c, self._index[a]]) for a in live}
            else:
                joint = {a: np.asarray(actions[c, self._index[a]], dtype=np.float32) for a in live}
            obs, rewards, terms, truncs, infos = env.step(joint)
            values = [float(r) for r in rewards.values()]
            if values:
                reward[c] = float(np.mean(values)) if self.team_reward == "mean" else float(np.sum(values))
            self._cur_obs[c], self._cur_info[c] = obs, infos
            self._live[c] = [a for a in env.agents if not (terms.get(a, False) or truncs.get(a, False))]
            if not self._live[c]:
                if any(truncs.values()):
                    # the env truncated itself: end the episode as a truncation at this step
                    self.step_count[c] = self.episode_limit - 1
                else:
                    terminated[c] = True
        return reward, terminated, {}

    def _write_observations(self, copies: np.ndarray | None) -> None:
        which = range(self.num_envs) if copies is None else copies.tolist()
        N, O = self.n_agents, self.obs_dim
        for c in which:
            live = set(self._live[c])
            obs_c, info_c = self._cur_obs[c], self._cur_info[c]
            self._obs[c] = 0.0
            if self.discrete:
                self._avail[c] = False
            for agent, i in self._index.items():
                value = obs_c.get(agent)
                mask = None
                if isinstance(value, dict):
                    mask = value.get("action_mask")
                    value = value.get("observation")
                if value is not None:
                    flat = np.asarray(value, dtype=np.float32).reshape(-1)
                    self._obs[c, i, : flat.size] = flat
                if self.discrete:
                    info = info_c.get(agent, {}) if isinstance(info_c, dict) else {}
                    if mask is None and isinstance(info, dict):
                        mask = info.get("action_mask")
                    if agent not in live:
                        self._avail[c, i, 0] = True
                    elif mask is not None:
                        m = np.asarray(mask).astype(bool).reshape(-1)
                        self._avail[c, i, : m.size] = m
                    else:
                        self._avail[c, i, : self._action_counts[i]] = True
                self._alive[c, i] = agent in live
            if self._has_state:
                self._state[c] = np.asarray(self.envs[c].state(), dtype=np.float32).reshape(-1)
            else:
                self._state[c] = self._obs[c].reshape(N * O)

    def _fallback_actions(self) -> np.ndarray:
        return np.zeros((self.num_envs, self.n_agents), dtype=np.int64)

    def close(self) -> None:
        for env in self.envs:
            env.close()


def to_batched(env: Any, n_envs: int = 1, **kwargs: Any) -> BatchedMultiAgentEnv:
    """A ``BatchedMultiAgentEnv`` from a batched env (unchanged), a ParallelEnv, a factory or a list of factories.

    A single ParallelEnv instance gives one copy; a zero-argument factory gives ``n_envs`` copies.
    """
    if isinstance(env, BatchedMultiAgentEnv):
        return env
    if isinstance(env, (list, tuple)):
        return PettingZooBatchedEnv(list(env), **kwargs)
    if hasattr(env, "possible_agents"):
        return PettingZooBatchedEnv([env], **kwargs)
    if callable(env):
        return PettingZooBatchedEnv([env] * int(n_envs), **kwargs)
    raise TypeError(
        f"cannot use {type(env).__name__} as a multi-agent env: "
        "give a BatchedMultiAgentEnv, a registered id, a PettingZoo ParallelEnv or a factory"
    )
