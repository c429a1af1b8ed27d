"""The one environment contract: ``BatchedMultiAgentEnv`` steps B independent copies at once.

Every task of depp-marl (discrete and continuous predator-prey, each battle map, each matrix
game) subclasses :class:`BatchedMultiAgentEnv` and implements four hooks on numpy arrays over
all copies:

- ``_reset_copies(copies, options)``: start new episodes in the listed copies;
- ``_step_copies(actions, invalid)``: advance every copy by one step, return the team reward,
  the termination flags and the task's per-copy info;
- ``_write_observations(copies)``: write obs, state, available actions and agent liveness of the
  listed copies into the preallocated output buffers;
- ``_fallback_actions()``: the action executed instead of an unavailable one (``invalid_action="noop"``).

Everything else (time limit, truncation versus termination, same-step auto-reset with the
``final_*`` entries, per-copy seeding, validation of actions, episode statistics) lives here, once.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces

from depp_envs.core.checks import check_bool, check_choice, check_int, holds_bool
from depp_envs.core.random import CopyStreams, copy_seeds

#: arrays up to this many elements are tested as Python lists in the per-step checks (cheaper than
#: a numpy reduction's fixed call cost at small batch sizes)
_SMALL = 64

INVALID_ACTION_MODES = ("raise", "noop")


@dataclass
class Step:
    """What ``reset`` and ``step`` return: arrays over the B copies.

    Attributes:
        obs: ``[B, N, O]`` float32 per-agent observations.
        state: ``[B, S]`` float32 global state.
        avail_actions: ``[B, N, A]`` bool available actions (``A = 0`` for continuous actions).
        reward: ``[B]`` float64 team reward of the step (zeros after ``reset``).
        terminated: ``[B]`` bool, the episode ended naturally (no bootstrapping).
        truncated: ``[B]`` bool, the episode hit ``episode_limit`` without terminating.
        agent_alive: ``[B, N]`` bool, False for agents that are out of the episode (dead units);
            they keep a zero observation and only their no-op available.
        info: dict of ``[B]`` arrays (``invalid_actions``, ``episode_return``, ``episode_length``,
            the task statistics of ``info_dtypes``; the same keys and dtypes at reset, as zeros) and,
            when a copy ended and was auto-reset, ``final_obs``,
            ``final_state``, ``final_avail_actions`` and ``final_agent_alive``.
    """

    obs: np.ndarray
    state: np.ndarray
    avail_actions: np.ndarray
    reward: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    agent_alive: np.ndarray
    info: dict[str, np.ndarray] = field(default_factory=dict)


def resolve_episode_limit(episode_limit: int | None, max_cycles: int | None, default: int, where: str = "") -> int:
    """Merge ``episode_limit`` and its PettingZoo alias ``max_cycles``; both given must agree (``where``: the env name in errors)."""
    if episode_limit is not None and max_cycles is not None and episode_limit != max_cycles:
        raise ValueError(
            f"{where + ': ' if where else ''}episode_limit={episode_limit} and max_cycles={max_cycles} disagree; "
            "max_cycles is an alias of episode_limit, give one of them"
        )
    value = episode_limit if episode_limit is not None else max_cycles
    if value is None:
        value = default
    return check_int(where, "episode_limit", value, minimum=1)


def check_unknown_kwargs(env_name: str, kwargs: dict[str, Any], allowed: list[str] | None = None) -> None:
    """Refuse configuration keys a task does not know, listing the allowed ones."""
    if kwargs:
        allowed_text = f"; allowed keys: {', '.join(sorted(allowed))}" if allowed else ""
        raise ValueError(f"{env_name}: unknown configuration key(s) {sorted(kwargs)}{allowed_text}")


class BatchedMultiAgentEnv(abc.ABC):
    """B independent copies of a cooperative multi-agent task, stepped with numpy arrays.

    Args:
        num_envs: number of copies B (>= 1).
        possible_agents: agent names, in array order.
        observation_space: per-agent observation space, a ``Box`` of shape ``(O,)``.
        action_space: per-agent action space, ``Discrete(A)`` or ``Box(low, high, (d,))``.
        state_space: global state space, a ``Box`` of shape ``(S,)``.
        episode_limit: steps after which an episode is truncated.
        invalid_action: ``"raise"`` (default) refuses unavailable actions with a ``ValueError``;
            ``"noop"`` executes the task's fallback and counts it in ``info["invalid_actions"]``.
        autoreset: reset a copy inside the ``step`` that ends it (default). With False a finished
            copy must be reset with ``reset()`` before the next ``step`` (used by the B = 1 adapters).
        copy_outputs: return fresh arrays (default). With False the returned arrays are the env's
            own buffers, valid until the next call: faster for collectors that copy anyway.
        clip_actions: continuous actions only: clip out-of-bounds values instead of refusing them.
        render_mode: ``None``, ``"human"`` or ``"rgb_array"``; the adapters act on it.
    """

    metadata: ClassVar[dict[str, Any]] = {"name": "batched_env", "render_modes": ["human", "rgb_array"], "render_fps": 10}
    #: short env name used in error messages
    env_name: ClassVar[str] = "batched_env"
    #: the task's own ``info`` entries and their dtypes: every step returns them, and ``reset`` returns
    #: them as zeros, so that ``info`` has the same keys and types at reset and at every step
    #: (frameworks such as TorchRL build their specs from the reset)
    info_dtypes: ClassVar[dict[str, type]] = {}

    def __init__(
        self,
        *,
        num_envs: int,
        possible_agents: list[str],
        observation_space: spaces.Box,
        action_space: spaces.Discrete | spaces.Box,
        state_space: spaces.Box,
        episode_limit: int,
        invalid_action: str = "raise",
        autoreset: bool = True,
        copy_outputs: bool = True,
        clip_actions: bool = False,
        render_mode: str | None = None,
    ) -> None:
        num_envs = check_int(self.env_name, "num_envs", num_envs, minimum=1)
        autoreset = check_bool(self.env_name, "autoreset", autoreset)
        copy_outputs = check_bool(self.env_name, "copy_outputs", copy_outputs)
        clip_actions = check_bool(self.env_name, "clip_actions", clip_actions)
        check_choice(self.env_name, "invalid_action", invalid_action, INVALID_ACTION_MODES)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"{self.env_name}: render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        if not isinstance(observation_space, spaces.Box) or len(observation_space.shape) != 1:
            raise TypeError("observation_space must be a 1-D Box")
        if not isinstance(state_space, spaces.Box) or len(state_space.shape) != 1:
            raise TypeError("state_space must be a 1-D Box")
        if not isinstance(action_space, (spaces.Discrete, spaces.Box)):
            raise TypeError("action_space must be Discrete or a 1-D Box")
        self.num_envs = int(num_envs)
        self.possible_agents = list(possible_agents)
        self.agents = list(possible_agents)
        self.n_agents = len(self.possible_agents)
        self.observation_space = observation_space
        self.action_space = action_space
        self.state_space = state_space
        self.episode_limit = int(episode_limit)
        self.invalid_action = invalid_action
        self.autoreset = bool(autoreset)
        self.copy_outputs = bool(copy_outputs)
        self.clip_actions = bool(clip_actions)
        self.render_mode = render_mode
        self.discrete = isinstance(action_space, spaces.Discrete)
        self.n_actions = int(action_space.n) if self.discrete else 0
        self.obs_dim = int(observation_space.shape[0])
        self.state_dim = int(state_space.shape[0])

        B, N = self.num_envs, self.n_agents
        # output buffers, written by the task through _write_observations
        self._obs = np.zeros((B, N, self.obs_dim), dtype=np.float32)
        self._state = np.zeros((B, self.state_dim), dtype=np.float32)
        self._avail = np.zeros((B, N, self.n_actions), dtype=bool)
        self._alive = np.ones((B, N), dtype=bool)
        self._final_obs = np.zeros_like(self._obs)
        self._final_state = np.zeros_like(self._state)
        self._final_avail = np.zeros_like(self._avail)
        self._final_alive = np.zeros_like(self._alive)
        # episode bookkeeping
        self.step_count = np.zeros(B, dtype=np.int64)
        self._episode_return = np.zeros(B, dtype=np.float64)
        self._needs_reset = np.ones(B, dtype=bool)
        self._pending_resets = True  # some copy may need reset(): only then is _needs_reset searched
        self._all_copies = np.arange(B)
        # flat index of (copy, agent, action 0) in ``_avail``: the availability of every chosen action is one take
        self._avail_row_start = np.arange(B * N, dtype=np.int64).reshape(B, N) * max(self.n_actions, 1)
        self._none_invalid = np.zeros((B, N), dtype=bool)
        self._none_invalid.flags.writeable = False
        self._zero_invalid_counts = np.zeros(B, dtype=np.int64)
        # two streams per copy: one for dynamics, one for resets (so draws stay aligned across copies)
        self.random = CopyStreams(B)
        self.reset_random = CopyStreams(B)
        self._seeded = False

    # ----------------------------------------------------------------------------- task hooks
    @abc.abstractmethod
    def _reset_copies(self, copies: np.ndarray, options: dict[str, Any] | None) -> None:
        """Start a new episode in each listed copy (draw from ``self.reset_random``)."""

    @abc.abstractmethod
    def _step_copies(self, actions: np.ndarray, invalid: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """Advance all copies; return ``(reward [B], terminated [B] bool, info of [B] arrays)``.

        ``actions`` are validated (unavailable ones already replaced when ``invalid_action="noop"``),
        ``invalid [B, N]`` marks the replaced ones. Draw randomness from ``self.random``.
        """

    @abc.abstractmethod
    def _write_observations(self, copies: np.ndarray | None) -> None:
        """Write ``_obs``, ``_state``, ``_avail`` and ``_alive`` of the listed copies (None: all)."""

    def _fallback_actions(self) -> np.ndarray:
        """``[B, N]`` actions executed in place of unavailable ones with ``invalid_action="noop"``."""
        raise NotImplementedError(f"{self.env_name} defines no fallback for unavailable actions")

    def render_rgb(self, env_index: int = 0) -> np.ndarray:
        """An ``H x W x 3`` uint8 picture of copy ``env_index``."""
        raise NotImplementedError(f"{self.env_name} has no renderer")

    # ----------------------------------------------------------------------------- public API
    def seed(self, seed: int | None) -> None:
        """Re-create every copy's generators from :meth:`copy_seed_sequences` (fresh entropy for None)."""
        children = [s.spawn(2) for s in self.copy_seed_sequences(seed)]
        self.random.seed([c[0] for c in children])
        self.reset_random.seed([c[1] for c in children])
        self._seeded = True

    def copy_seed_sequences(self, seed: int | None) -> list[np.random.SeedSequence]:
        """The root seed material of every copy: copy j gets ``SeedSequence(seed + j)`` (docs/reference/interfaces.md §9)."""
        return [s if isinstance(s, np.random.SeedSequence) else np.random.SeedSequence(s) for s in copy_seeds(seed, self.num_envs)]

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> Step:
        """Reset every copy; ``seed`` re-creates the generators, without it the streams continue."""
        if seed is not None or not self._seeded:
            self.seed(seed)
        self.step_count[:] = 0
        self._episode_return[:] = 0.0
        self._reset_copies(self._all_copies, options)
        self._write_observations(None)
        self._needs_reset[:] = False
        self._pending_resets = False
        B = self.num_envs
        info = {
            "invalid_actions": np.zeros(B, dtype=np.int64),
            "episode_return": np.zeros(B, dtype=np.float64),
            "episode_length": np.zeros(B, dtype=np.int64),
            **{key: np.zeros(B, dtype=dtype) for key, dtype in self.info_dtypes.items()},
        }
        return self._make_step(np.zeros(B, dtype=np.float64), np.zeros(B, dtype=bool), np.zeros(B, dtype=bool), info)

    def step(self, actions: np.ndarray) -> Step:
        """Advance every copy by one step with ``actions`` of shape ``[B, N]`` (or ``[B, N, d]``)."""
        if self._pending_resets and self._needs_reset.any():
            first = int(np.flatnonzero(self._needs_reset)[0])
            raise RuntimeError(f"{self.env_name}: copy {first} needs reset() before step()")
        actions, invalid = self._validate_actions(actions)
        reward, terminated, info = self._step_copies(actions, invalid)
        reward = np.asarray(reward, dtype=np.float64)
        terminated = np.asarray(terminated, dtype=bool)
        # out-of-place updates rebound to the attributes: at small B a numpy in-place update costs
        # several times a fresh array
        self.step_count = step_count = self.step_count + 1
        truncated = (step_count >= self.episode_limit) > terminated  # limit reached and not terminated
        self._episode_return = self._episode_return + reward
        self._write_observations(None)
        done = terminated | truncated
        info["invalid_actions"] = self._zero_invalid_counts.copy() if invalid is self._none_invalid else invalid.sum(axis=1)
        info["episode_return"] = self._episode_return.copy()
        info["episode_length"] = step_count.copy()
        if (True in done.tolist()) if done.size <= _SMALL else done.any():
            ended = np.flatnonzero(done)
            if self.autoreset:
                np.copyto(self._final_obs, self._obs)
                np.copyto(self._final_state, self._state)
                np.copyto(self._final_avail, self._avail)
                np.copyto(self._final_alive, self._alive)
                self.step_count[ended] = 0
                self._episode_return[ended] = 0.0
                self._reset_copies(ended, None)
                self._write_observations(ended)
                info["final_obs"] = self._final_obs.copy() if self.copy_outputs else self._final_obs
                info["final_state"] = self._final_state.copy() if self.copy_outputs else self._final_state
                info["final_avail_actions"] = self._final_avail.copy() if self.copy_outputs else self._final_avail
                info["final_agent_alive"] = self._final_alive.copy() if self.copy_outputs else self._final_alive
            else:
                self._needs_reset[ended] = True
                self._pending_resets = True
        return self._make_step(reward, terminated, truncated, info)

    @property
    def avail_actions(self) -> np.ndarray:
        """``[B, N, A]`` bool available actions of the current state (read-only view)."""
        view = self._avail.view()
        view.flags.writeable = False
        return view

    def close(self) -> None:
        """Release resources (renderers); the batched core holds none by default."""

    # ----------------------------------------------------------------------------- internals
    def _make_step(self, reward: np.ndarray, terminated: np.ndarray, truncated: np.ndarray, info: dict) -> Step:
        if self.copy_outputs:
            return Step(self._obs.copy(), self._state.copy(), self._avail.copy(), reward, terminated, truncated, self._alive.copy(), info)
        return Step(self._obs, self._state, self._avail, reward, terminated, truncated, self._alive, info)

    def action_out_of_range(self, action: int, agent: int, copy: int) -> ValueError:
        """The error for a discrete action outside ``0..n_actions - 1`` (the adapters raise it too)."""
        return ValueError(
            f"{self.env_name}: action {action} of agent {self.possible_agents[agent]!r} (copy {copy}) "
            f"is out of range; actions are 0..{self.n_actions - 1}"
        )

    def discrete_dtype_error(self, dtype: np.dtype, agent: str | None = None, value: Any = None) -> ValueError:
        """The error for discrete actions that are not integers (bools, floats, strings, complex); ``agent``: whose."""
        whose = f" (agent {agent!r} sent {value!r})" if agent is not None else ""
        return ValueError(f"{self.env_name}: discrete actions must be integers, got dtype {dtype}{whose}")

    def continuous_dtype_error(self, dtype: np.dtype, agent: str | None = None, value: Any = None) -> ValueError:
        """The error for continuous actions that are not real numbers (bools, strings, complex); ``agent``: whose."""
        whose = f" (agent {agent!r} sent {value!r})" if agent is not None else ""
        return ValueError(f"{self.env_name}: continuous actions must be real numbers (ints or floats), got dtype {dtype}{whose}")

    def _refuse_discrete_dtype(self, arr: np.ndarray) -> None:
        # Python ints beyond int64 arrive as an object array: report the first as out of range
        if arr.dtype.kind == "O":
            for (b, n), value in np.ndenumerate(arr):
                if type(value) is int and not 0 <= value < self.n_actions:
                    raise self.action_out_of_range(value, n, b)
        raise self.discrete_dtype_error(arr.dtype)

    def as_action_array(self, actions: Any) -> np.ndarray:
        """``actions`` as an array; a list holding bools is refused (numpy would read True as 1)."""
        arr = np.asarray(actions)
        if not isinstance(actions, np.ndarray) and arr.dtype.kind in "iuf" and holds_bool(actions):
            raise self.discrete_dtype_error(np.dtype(bool)) if self.discrete else self.continuous_dtype_error(np.dtype(bool))
        return arr

    def _validate_actions(self, actions: Any) -> tuple[np.ndarray, np.ndarray]:
        B, N = self.num_envs, self.n_agents
        arr = actions if type(actions) is np.ndarray else self.as_action_array(actions)
        if self.discrete:
            if arr.shape != (B, N):
                raise ValueError(f"{self.env_name}: actions must have shape (num_envs={B}, n_agents={N}), got {arr.shape}")
            if arr.dtype.kind not in "iu":
                self._refuse_discrete_dtype(arr)
            arr = arr.astype(np.int64, copy=False)
            # one pass over the actions: negatives wrap to huge values as unsigned; small batches are
            # checked as Python lists, which costs less than a numpy reduction's call overhead
            unsigned = arr.view(np.uint64)
            top = max(unsigned.ravel().tolist()) if arr.size <= _SMALL else int(unsigned.max())
            if top >= self.n_actions:
                bad = (arr < 0) | (arr >= self.n_actions)
                b, n = (int(i) for i in np.argwhere(bad)[0])
                raise self.action_out_of_range(int(arr[b, n]), n, b)
            ok = self._avail.reshape(-1).take(self._avail_row_start + arr)
            if all(ok.ravel().tolist()) if arr.size <= _SMALL else ok.all():
                return arr, self._none_invalid
            invalid = ~ok
            if self.invalid_action == "raise":
                b, n = (int(i) for i in np.argwhere(invalid)[0])
                mask = self._avail[b, n].astype(np.int8).tolist()
                raise ValueError(
                    f"{self.env_name}: action {int(arr[b, n])} of agent {self.possible_agents[n]!r} (copy {b}) "
                    "is unavailable; available-action mask "
                    f"{mask}. Mask actions, or build the env with invalid_action='noop' to execute the fallback instead"
                )
            arr = np.where(invalid, self._fallback_actions(), arr)
            return arr, invalid
        d = self.action_space.shape
        if arr.shape != (B, N, *d):
            raise ValueError(f"{self.env_name}: actions must have shape {(B, N, *d)}, got {arr.shape}")
        if arr.dtype.kind not in "fiu":
            raise self.continuous_dtype_error(arr.dtype)
        arr = arr.astype(np.float32, copy=False)
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{self.env_name}: continuous actions must be finite, got NaN or inf")
        low, high = self.action_space.low, self.action_space.high
        out = (arr < low) | (arr > high)
        if out.any():
            if not self.clip_actions:
                b, n = (int(i) for i in np.argwhere(out.any(axis=-1))[0])
                raise ValueError(
                    f"{self.env_name}: action {arr[b, n].tolist()} of agent {self.possible_agents[n]!r} (copy {b}) "
                    f"is outside [{low.min()}, {high.max()}]; pass clip_actions=True to clip instead"
                )
            arr = np.clip(arr, low, high)
        return arr, self._none_invalid

    def __repr__(self) -> str:
        return f"{type(self).__name__}(num_envs={self.num_envs}, n_agents={self.n_agents})"
