"""Wrappers on the batched contract: reward transforms usable on any task (docs/env_contract.md).

A wrapper is itself a :class:`BatchedMultiAgentEnv`, so everything that accepts a batched env
(the algorithms, the PettingZoo and gymnasium adapters, ``make_batched``) accepts a wrapped one.
It forwards every attribute it does not define to the wrapped env (``env.payoff_table``,
``env.episode_limit = 50`` ...).

Reward shaping (the paper's recommendation on the non-monotonic matrix game, −12 -> −0.5)::

    from depp_envs.core.wrappers import RewardMap
    env = RewardMap(make_batched("matrix_games/NonMonotonic-v0", 32), {-12: -0.5})
    # or, through any constructor of the registry (batched, PettingZoo, gymnasium):
    env = make_batched("matrix_games/NonMonotonic-v0", 32, reward_map={-12: -0.5})
    env = depp_envs.make("depp/DiscretePP-punish-v0", reward_map={-2: -0.5})

What changes and what does not: only ``Step.reward`` (the team reward the learner sees) is
transformed. ``info["episode_return"]`` stays the task's own, unshaped return, so test returns and
learning curves measure the task's objective and stay comparable across shaping settings; the
shaped running return is in ``info["shaped_episode_return"]``.

For third-party PettingZoo envs (per-agent rewards) use :class:`RewardMapParallelWrapper`.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from pettingzoo.utils.wrappers import BaseParallelWrapper

from depp_envs.core.batched import BatchedMultiAgentEnv, Step

#: what a value not in the map does: "pass" (unchanged, the default) or "raise" (ValueError)
UNMATCHED_MODES = ("pass", "raise")


class BatchedEnvWrapper(BatchedMultiAgentEnv):
    """Base of the batched wrappers: delegates the whole contract to ``env``.

    Attributes it does not define are read from (and written to) the wrapped env. Subclasses
    override :meth:`reset` / :meth:`step` and list their own attributes in ``_own_attributes``.
    """

    _own_attributes: tuple[str, ...] = ("env", "metadata")

    def __init__(self, env: BatchedMultiAgentEnv) -> None:  # no super().__init__: the wrapped env owns the buffers
        if not isinstance(env, BatchedMultiAgentEnv):
            raise TypeError(f"{type(self).__name__}: env must be a BatchedMultiAgentEnv, got {type(env).__name__}")
        object.__setattr__(self, "env", env)
        object.__setattr__(self, "metadata", env.metadata)

    def __getattr__(self, name: str) -> Any:  # only called for names not found on the wrapper
        if name == "env":  # during unpickling, before __init__ ran
            raise AttributeError(name)
        return getattr(self.env, name)

    def __setattr__(self, name: str, value: Any) -> None:
        if name in type(self)._own_attributes:
            object.__setattr__(self, name, value)
        else:
            setattr(self.env, name, value)

    @property
    def env_name(self) -> str:  # type: ignore[override]
        return self.env.env_name

    @property
    def unwrapped(self) -> BatchedMultiAgentEnv:
        """The innermost task."""
        inner = self.env
        return inner.unwrapped if isinstance(inner, BatchedEnvWrapper) else inner

    # the abstract hooks are the wrapped task's business; reset/step never reach them here
    def _reset_copies(self, copies: np.ndarray, options: dict[str, Any] | None) -> None:
        self.env._reset_copies(copies, options)

    def _step_copies(self, actions: np.ndarray, invalid: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        return self.env._step_copies(actions, invalid)

    def _write_observations(self, copies: np.ndarray | None) -> None:
        self.env._write_observations(copies)

    def _fallback_actions(self) -> np.ndarray:
        return self.env._fallback_actions()

    def seed(self, seed: int | None) -> None:
        self.env.seed(seed)

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> Step:
        return self.env.reset(seed=seed, options=options)

    def step(self, actions: np.ndarray) -> Step:
        return self.env.step(actions)

    @property
    def avail_actions(self) -> np.ndarray:
        return self.env.avail_actions

    def render_rgb(self, env_index: int = 0) -> np.ndarray:
        return self.env.render_rgb(env_index)

    def close(self) -> None:
        self.env.close()

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.env!r})"


class TransformReward(BatchedEnvWrapper):
    """Apply ``fn`` to the team reward of every step: ``reward [B] float64 -> [B]``.

    ``fn`` must return an array of the same shape with finite values (checked on every step, with
    a ``ValueError`` naming the env otherwise). ``info["episode_return"]`` keeps the task's own
    return; ``info["shaped_episode_return"]`` holds the running sum of the transformed rewards.
    """

    _own_attributes = (*BatchedEnvWrapper._own_attributes, "fn", "_shaped_return")

    def __init__(self, env: BatchedMultiAgentEnv, fn: Callable[[np.ndarray], np.ndarray]) -> None:
        super().__init__(env)
        if not callable(fn):
            raise TypeError(f"{type(self).__name__}: fn must be callable (reward array -> reward array), got {type(fn).__name__}")
        self.fn = fn
        self._shaped_return = np.zeros(env.num_envs, dtype=np.float64)

    def transform(self, reward: np.ndarray) -> np.ndarray:
        """The transformed ``[B]`` rewards (validated)."""
        out = np.asarray(self.fn(reward), dtype=np.float64)
        if out.shape != reward.shape:
            raise ValueError(f"{self.env_name}: reward transform returned shape {out.shape}, expected {reward.shape}")
        if not np.all(np.isfinite(out)):
            raise ValueError(f"{self.env_name}: reward transform returned a non-finite reward {out.tolist()}")
        return out

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> Step:
        step = self.env.reset(seed=seed, options=options)
        self._shaped_return[:] = 0.0
        step.info["shaped_episode_return"] = self._shaped_return.copy()
        return step

    def step(self, actions: np.ndarray) -> Step:
        step = self.env.step(actions)
        step.reward = self.transform(step.reward)
        self._shaped_return += step.reward
        step.info["shaped_episode_return"] = self._shaped_return.copy()
        done = step.terminated | step.truncated
        if done.any():
            self._shaped_return[done] = 0.0
        return step


def _as_number(value: Any, what: str) -> float:
    """A finite float from a real number or a numeric string (JSON object keys are strings)."""
    if isinstance(value, str):
        try:
            number = float(value)
        except ValueError:
            raise TypeError(f"reward_map: {what} {value!r} is not a number") from None
    elif isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"reward_map: {what} must be a real number, got {value!r} ({type(value).__name__})")
    else:
        number = float(value)
    if not np.isfinite(number):
        raise ValueError(f"reward_map: {what} must be finite, got {value!r}")
    return number


def parse_reward_map(mapping: Mapping[Any, Any] | Sequence[Sequence[Any]]) -> tuple[np.ndarray, np.ndarray]:
    """``{from: to}`` or ``[[from, to], ...]`` -> (sorted ``from`` values, matching ``to`` values), validated.

    Keys and values are real numbers (numeric strings such as ``"-12"`` are read as numbers, so a
    map survives a JSON round trip); booleans, ``None``, NaN and infinities are refused, and so is
    the same ``from`` value given twice.
    """
    if isinstance(mapping, Mapping):
        pairs = list(mapping.items())
    elif isinstance(mapping, Sequence) and not isinstance(mapping, (str, bytes)):
        pairs = []
        for i, pair in enumerate(mapping):
            if not isinstance(pair, Sequence) or isinstance(pair, (str, bytes)) or len(pair) != 2:
                raise TypeError(f"reward_map: entry {i} must be a [from, to] pair, got {pair!r}")
            pairs.append((pair[0], pair[1]))
    else:
        raise TypeError(f"reward_map must be a mapping {{from: to}} or a list of [from, to] pairs, got {type(mapping).__name__}")
    if not pairs:
        raise ValueError("reward_map is empty; give at least one {from: to} entry")
    keys = np.array([_as_number(k, "key") for k, _ in pairs], dtype=np.float64)
    values = np.array([_as_number(v, f"value of key {k!r}") for k, v in pairs], dtype=np.float64)
    order = np.argsort(keys, kind="stable")
    keys, values = keys[order], values[order]
    duplicate = np.flatnonzero(np.diff(keys) == 0)
    if duplicate.size:
        raise ValueError(f"reward_map: key {keys[duplicate[0]]} is given twice")
    return keys, values


class RewardMap(TransformReward):
    """Replace team rewards by a lookup table, e.g. ``{-12: -0.5}`` (the paper's reshaped matrix game).

    Args:
        env: any batched env.
        mapping: ``{from: to}`` or ``[[from, to], ...]`` of real numbers (see :func:`parse_reward_map`).
        unmatched: a reward equal to no key is passed through unchanged with ``"pass"`` (default),
            or refused with a ``ValueError`` naming the env, the copy and the reward with ``"raise"``.
        atol: a reward ``r`` matches key ``k`` when ``|r - k| <= atol`` (default 0: exact equality of
            the float64 rewards). Keys must be more than ``2 * atol`` apart, so at most one matches.

    Semantics: the step's team reward of each copy is looked up as a whole (the sum the task
    computed, not its components); each copy matches at most one key; the map is applied to
    ``Step.reward`` only (``info["episode_return"]`` stays unshaped, see the module docstring).
    """

    _own_attributes = (*TransformReward._own_attributes, "keys", "values", "unmatched", "atol")

    def __init__(
        self, env: BatchedMultiAgentEnv, mapping: Mapping[Any, Any] | Sequence[Sequence[Any]], unmatched: str = "pass", atol: float = 0.0
    ) -> None:
        if unmatched not in UNMATCHED_MODES:
            raise ValueError(f"RewardMap: unmatched must be one of {UNMATCHED_MODES}, got {unmatched!r}")
        if isinstance(atol, bool) or not isinstance(atol, numbers.Real) or not atol >= 0 or not np.isfinite(atol):
            raise ValueError(f"RewardMap: atol must be a finite number >= 0, got {atol!r}")
        keys, values = parse_reward_map(mapping)
        if keys.size > 1 and np.min(np.diff(keys)) <= 2 * atol:
            raise ValueError(f"RewardMap: keys closer than 2 * atol = {2 * atol} would match the same reward; lower atol")
        super().__init__(env, self._lookup)
        self.keys, self.values = keys, values
        self.unmatched = unmatched
        self.atol = float(atol)

    @property
    def mapping(self) -> dict[float, float]:
        """The map as ``{from: to}`` floats."""
        return dict(zip(self.keys.tolist(), self.values.tolist()))

    def _lookup(self, reward: np.ndarray) -> np.ndarray:
        match = np.abs(reward[:, None] - self.keys[None, :]) <= self.atol  # [B, K]
        hit = match.any(axis=1)
        if self.unmatched == "raise" and not hit.all():
            b = int(np.flatnonzero(~hit)[0])
            raise ValueError(
                f"{self.env_name}: reward {float(reward[b])!r} of copy {b} is not in the reward map (keys {self.keys.tolist()}); "
                "add it or build the map with unmatched='pass'"
            )
        return np.where(hit, self.values[np.argmax(match, axis=1)], reward)

    def __repr__(self) -> str:
        return f"RewardMap({self.env!r}, {self.mapping}, unmatched={self.unmatched!r})"


def apply_reward_map(env: BatchedMultiAgentEnv, reward_map: Any) -> BatchedMultiAgentEnv:
    """``env`` wrapped in a :class:`RewardMap` (``None``: unchanged).

    ``reward_map`` is a map or pair list, or ``{"map": ..., "unmatched": ..., "atol": ...}`` for the options.
    This is what the ``reward_map=`` configuration key of every registered id does.
    """
    if reward_map is None:
        return env
    if isinstance(reward_map, Mapping) and "map" in reward_map:
        extra = set(reward_map) - {"map", "unmatched", "atol"}
        if extra:
            raise ValueError(f"reward_map: unknown option(s) {sorted(extra)}; allowed: map, unmatched, atol")
        return RewardMap(env, reward_map["map"], unmatched=reward_map.get("unmatched", "pass"), atol=reward_map.get("atol", 0.0))
    return RewardMap(env, reward_map)


class RewardMapParallelWrapper(BaseParallelWrapper):
    """The same reward map on any PettingZoo ``ParallelEnv``: each agent's reward is looked up on its own.

    Args and semantics as :class:`RewardMap` (``unmatched``, ``atol``); the rewards dict keeps its agents.
    """

    def __init__(self, env: Any, mapping: Mapping[Any, Any] | Sequence[Sequence[Any]], unmatched: str = "pass", atol: float = 0.0) -> None:
        super().__init__(env)
        if unmatched not in UNMATCHED_MODES:
            raise ValueError(f"RewardMapParallelWrapper: unmatched must be one of {UNMATCHED_MODES}, got {unmatched!r}")
        if isinstance(atol, bool) or not isinstance(atol, numbers.Real) or not atol >= 0 or not np.isfinite(atol):
            raise ValueError(f"RewardMapParallelWrapper: atol must be a finite number >= 0, got {atol!r}")
        self.keys, self.values = parse_reward_map(mapping)
        if self.keys.size > 1 and np.min(np.diff(self.keys)) <= 2 * atol:
            raise ValueError(f"RewardMapParallelWrapper: keys closer than 2 * atol = {2 * atol}; lower atol")
        self.unmatched = unmatched
        self.atol = float(atol)

    def _map_one(self, agent: str, reward: Any) -> Any:
        distance = np.abs(float(reward) - self.keys)
        hits = np.flatnonzero(distance <= self.atol)
        if hits.size:
            return float(self.values[hits[0]])
        if self.unmatched == "raise":
            raise ValueError(f"reward {reward!r} of agent {agent!r} is not in the reward map (keys {self.keys.tolist()})")
        return reward

    def step(self, actions: dict) -> tuple[dict, dict, dict, dict, dict]:
        obs, rewards, terms, truncs, infos = super().step(actions)
        return obs, {a: self._map_one(a, r) for a, r in rewards.items()}, terms, truncs, infos
