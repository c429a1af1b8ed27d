"""The episode replay buffer: a ring of whole, padded episodes with compact storage (docs/reference/algorithms.md §1).

Per episode ``b`` with ``L_b`` transitions the buffer stores, at indices ``t = 0..L_b``:
observations ``[N, O]``, state ``[S]``, available actions ``[N, A]`` (bit-packed) and actions
``[N]`` (``u_{L_b}`` is the action chosen at the final observation); at ``t = 0..L_b - 1`` the
team reward; and per episode the length and the separate ``terminated`` / ``truncated`` flags.
Everything beyond ``L_b`` is zero padding.

Storage dtypes are compact: observations and states as float16 (``"auto"``, when the space
bounds fit float16) or float32, or quantised to uint8 over the space's finite bounds
(``"uint8"``, for the largest maps); actions as uint8 / int16; available actions as bits.
:meth:`MultiAgentEpisodeBuffer.estimate_nbytes` gives the footprint without allocating it.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import torch
from gymnasium import spaces

BUFFER_DTYPES = ("auto", "float32", "float16", "uint8")
_FLOAT16_MAX = 65504.0


@dataclass
class EpisodeData:
    """Finished episodes as numpy arrays (what the collector hands to the buffer).

    ``obs [E, T+1, N, O]``, ``state [E, T+1, S]``, ``avail [E, T+1, N, A]`` bool,
    ``actions [E, T+1, N]`` int64 (``[E, T+1, N, d]`` float32 for continuous actions),
    ``reward [E, T]``, ``lengths [E]``, ``terminated [E]`` and ``truncated [E]`` bool.
    """

    obs: np.ndarray
    state: np.ndarray
    avail: np.ndarray
    actions: np.ndarray
    reward: np.ndarray
    lengths: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray

    def __len__(self) -> int:
        return int(self.lengths.shape[0])


@dataclass
class EpisodeBatch:
    """A training batch as torch tensors, truncated to its longest episode (``T = max L_b``).

    Attributes:
        obs: ``[B, T+1, N, O]`` float32.
        state: ``[B, T+1, S]`` float32.
        avail: ``[B, T+1, N, A]`` bool.
        actions: ``[B, T+1, N]`` int64 (float32 ``[B, T+1, N, d]`` for continuous actions).
        reward: ``[B, T]`` float32.
        terminated: ``[B, T]`` float32, ``d_t`` (1 only at ``t = L_b - 1`` of a terminated episode).
        mask: ``[B, T]`` float32, ``m_t = 1[t < L_b]``.
        lengths: ``[B]`` int64 ``L_b``.
        truncated: ``[B]`` bool.
    """

    obs: torch.Tensor
    state: torch.Tensor
    avail: torch.Tensor
    actions: torch.Tensor
    reward: torch.Tensor
    terminated: torch.Tensor
    mask: torch.Tensor
    lengths: torch.Tensor
    truncated: torch.Tensor

    @property
    def batch_size(self) -> int:
        return int(self.lengths.shape[0])

    @property
    def max_t(self) -> int:
        return int(self.reward.shape[1])


class _FieldCodec:
    """Encodes a float field into its storage dtype and back."""

    def __init__(self, dtype: str, space: spaces.Box, field: str) -> None:
        low = np.asarray(space.low, dtype=np.float64)
        high = np.asarray(space.high, dtype=np.float64)
        finite = bool(np.all(np.isfinite(low)) and np.all(np.isfinite(high)))
        if dtype == "auto":
            dtype = "float16" if finite and max(np.abs(low).max(), np.abs(high).max()) <= _FLOAT16_MAX else "float32"
        if dtype not in BUFFER_DTYPES:
            raise ValueError(f"buffer_dtype must be one of {BUFFER_DTYPES}, got {dtype!r}")
        if dtype == "uint8" and not finite:
            raise ValueError(f"buffer_dtype='uint8' quantises over the {field} space's bounds, which must be finite; got {space}")
        self.dtype = dtype
        self.np_dtype = {"float32": np.float32, "float16": np.float16, "uint8": np.uint8}[dtype]
        if dtype == "uint8":
            span = np.where(high > low, high - low, 1.0)
            self.low = low.astype(np.float32)
            self.scale = (span / 255.0).astype(np.float32)

    def encode(self, x: np.ndarray) -> np.ndarray:
        if self.dtype == "uint8":
            q = np.rint((x - self.low) / self.scale)
            return np.clip(q, 0, 255).astype(np.uint8)
        return x.astype(self.np_dtype, copy=False)

    def decode(self, x: np.ndarray) -> np.ndarray:
        if self.dtype == "uint8":
            return x.astype(np.float32) * self.scale + self.low
        return x.astype(np.float32, copy=False)

    def decode_torch(self, x: torch.Tensor) -> torch.Tensor:
        """:meth:`decode` on a tensor of stored values (the same float32 operations, vectorised by torch).

        numpy's float16 -> float32 conversion is a scalar loop; torch's is several times faster.
        """
        if self.dtype == "uint8":
            return x.to(torch.float32) * torch.from_numpy(self.scale) + torch.from_numpy(self.low)
        return x.to(torch.float32)


def available_memory_bytes() -> int | None:
    """The memory the kernel can still give processes (``MemAvailable`` of ``/proc/meminfo``); None where unknown."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


class MultiAgentEpisodeBuffer:
    """Ring of ``capacity`` whole episodes, each padded to ``episode_limit + 1`` indices.

    Args:
        capacity: number of episodes kept (``buffer_size``); the oldest is overwritten first.
        episode_limit: the longest episode (transitions).
        n_agents, observation_space, state_space, action_space: per-agent obs ``Box(O,)``, state
            ``Box(S,)`` and per-agent action space (``Discrete(A)`` or ``Box(d,)``).
        buffer_dtype: ``"auto"`` (float16 when the bounds allow it, else float32), ``"float32"``,
            ``"float16"`` or ``"uint8"`` (quantised over the finite space bounds) for obs and state.
        device: where sampled batches are placed.
        seed: seed of the sampling generator.
    """

    def __init__(
        self,
        capacity: int,
        episode_limit: int,
        n_agents: int,
        observation_space: spaces.Box,
        state_space: spaces.Box,
        action_space: spaces.Space,
        buffer_dtype: str = "auto",
        device: torch.device | str = "cpu",
        seed: int | None = None,
    ) -> None:
        if capacity < 1:
            raise ValueError(f"buffer_size must be >= 1, got {capacity}")
        self.capacity = int(capacity)
        self.episode_limit = int(episode_limit)
        self.n_agents = int(n_agents)
        self.obs_dim = int(observation_space.shape[0])
        self.state_dim = int(state_space.shape[0])
        self.discrete = isinstance(action_space, spaces.Discrete)
        self.n_actions = int(action_space.n) if self.discrete else 0
        self.device = torch.device(device)
        self.rng = np.random.default_rng(seed)
        self.obs_codec = _FieldCodec(buffer_dtype, observation_space, "observation")
        self.state_codec = _FieldCodec(buffer_dtype, state_space, "state")
        C, T1, N = self.capacity, self.episode_limit + 1, self.n_agents
        # np.zeros maps pages lazily: an unfilled buffer costs little resident memory
        self.obs = np.zeros((C, T1, N, self.obs_dim), dtype=self.obs_codec.np_dtype)
        self.state = np.zeros((C, T1, self.state_dim), dtype=self.state_codec.np_dtype)
        if self.discrete:
            self.avail_bytes = (self.n_actions + 7) // 8
            self.avail = np.zeros((C, T1, N, self.avail_bytes), dtype=np.uint8)
            action_dtype = np.uint8 if self.n_actions <= 256 else np.int16
            self.actions = np.zeros((C, T1, N), dtype=action_dtype)
        else:
            self.avail_bytes = 0
            self.avail = np.zeros((C, T1, N, 0), dtype=np.uint8)
            self.actions = np.zeros((C, T1, N, *action_space.shape), dtype=np.float32)
        self.reward = np.zeros((C, self.episode_limit), dtype=np.float32)
        self.lengths = np.zeros(C, dtype=np.int32)
        self.terminated = np.zeros(C, dtype=bool)
        self.truncated = np.zeros(C, dtype=bool)
        self.pos = 0  # next slot to write
        self.size = 0
        self.episodes_added = 0
        available = available_memory_bytes()
        if available is not None and self.nbytes > available:
            warnings.warn(
                f"replay buffer: {C} episodes x {T1} indices x {N} agents take {self.nbytes / 2**30:.1f} GiB when full, "
                f"more than the {available / 2**30:.1f} GiB of memory available now; the process will run out of memory "
                f"as the buffer fills. Lower buffer_size, store observations as buffer_dtype='uint8' "
                f"(now {np.dtype(self.obs_codec.np_dtype).name}), or run fewer trainings at a time",
                stacklevel=2,
            )

    # ------------------------------------------------------------------------------ memory
    @property
    def nbytes(self) -> int:
        """Bytes of the storage arrays (the footprint once full)."""
        arrays = (self.obs, self.state, self.avail, self.actions, self.reward, self.lengths, self.terminated, self.truncated)
        return int(sum(a.nbytes for a in arrays))

    @staticmethod
    def estimate_nbytes(
        capacity: int, episode_limit: int, n_agents: int, obs_dim: int, state_dim: int, n_actions: int, buffer_dtype: str = "float16"
    ) -> int:
        """Footprint of a full buffer of a discrete-action task without allocating it.

        ``buffer_dtype="float32_pymarl"`` gives the reference's layout for comparison (float32
        obs/state/reward, int32 avail, int64 actions, float32 one-hot actions, per-step flags).
        """
        C, T1, N = int(capacity), int(episode_limit) + 1, int(n_agents)
        if buffer_dtype == "float32_pymarl":
            per_step = 4 * (N * obs_dim + state_dim + N * n_actions + N * n_actions) + 8 * N + 4 * 3
            return C * T1 * per_step
        width = {"float32": 4, "float16": 2, "uint8": 1, "auto": 2}[buffer_dtype]
        action_bytes = 1 if n_actions <= 256 else 2
        per_step = width * (N * obs_dim + state_dim) + N * ((n_actions + 7) // 8) + N * action_bytes
        return C * T1 * per_step + C * int(episode_limit) * 4 + C * (4 + 1 + 1)

    # ------------------------------------------------------------------------------ writing
    def __len__(self) -> int:
        return self.size

    def add(self, episodes: EpisodeData) -> None:
        """Insert finished episodes (oldest slots are overwritten once full)."""
        E = len(episodes)
        if E == 0:
            return
        T1_in = episodes.obs.shape[1]
        if T1_in > self.episode_limit + 1:
            raise ValueError(f"episodes have {T1_in - 1} transitions, more than the buffer's episode_limit {self.episode_limit}")
        slots = (self.pos + np.arange(E)) % self.capacity
        for k, slot in enumerate(slots):
            L = int(episodes.lengths[k])
            prev = int(self.lengths[slot])
            if prev > L:  # clear what the overwritten, longer episode left beyond L (padding stays zero)
                self.obs[slot, L + 1 : prev + 1] = 0
                self.state[slot, L + 1 : prev + 1] = 0
                self.avail[slot, L + 1 : prev + 1] = 0
                self.actions[slot, L + 1 : prev + 1] = 0
                self.reward[slot, L:prev] = 0
            self.obs[slot, : L + 1] = self.obs_codec.encode(episodes.obs[k, : L + 1])
            self.state[slot, : L + 1] = self.state_codec.encode(episodes.state[k, : L + 1])
            if self.discrete:
                self.avail[slot, : L + 1] = np.packbits(episodes.avail[k, : L + 1], axis=-1, bitorder="little")
            self.actions[slot, : L + 1] = episodes.actions[k, : L + 1]
            self.reward[slot, :L] = episodes.reward[k, :L]
            self.lengths[slot] = L
            self.terminated[slot] = bool(episodes.terminated[k])
            self.truncated[slot] = bool(episodes.truncated[k])
        self.pos = int((self.pos + E) % self.capacity)
        self.size = min(self.size + E, self.capacity)
        self.episodes_added += E

    # ------------------------------------------------------------------------------ sampling
    def sample(self, k: int) -> EpisodeBatch:
        """``k`` distinct episodes drawn uniformly, longest first (ties in slot order).

        The order within a batch changes no loss (each sums over episodes) but for rounding: the
        sums run in another order, which is enough to send a seeded run elsewhere. Longest first
        lets a length-aware unroll (:meth:`~baselines.networks.agents.RNNAgent.unroll`) use the
        batch rows as they are, without sorting them and restoring the order afterwards.
        """
        if k > self.size:
            raise ValueError(f"cannot sample {k} episodes from a buffer holding {self.size}")
        idx = np.sort(self.rng.choice(self.size, size=k, replace=False))
        return self.gather(idx[np.argsort(-self.lengths[idx].astype(np.int64), kind="stable")])

    def sample_latest(self, k: int) -> EpisodeBatch:
        """The ``k`` most recently inserted episodes, with wrap-around (oldest first)."""
        if k > self.size:
            raise ValueError(f"cannot take the latest {k} episodes from a buffer holding {self.size}")
        idx = (self.pos - k + np.arange(k)) % self.capacity
        return self.gather(idx)

    def gather(self, idx: np.ndarray) -> EpisodeBatch:
        """The episodes in slots ``idx`` as a batch truncated to the longest of them.

        The large fields are gathered with torch ``index_select`` on zero-copy views of the storage
        and converted to float32 once, on the gathered rows only.
        """
        idx = np.asarray(idx, dtype=np.int64)
        lengths = self.lengths[idx].astype(np.int64)
        T = int(lengths.max())
        dev = self.device
        idx_t = torch.from_numpy(idx)

        def rows(storage: np.ndarray) -> torch.Tensor:  # [k, T+1, ...] in the storage dtype
            return torch.from_numpy(storage)[:, : T + 1].index_select(0, idx_t)

        obs = self.obs_codec.decode_torch(rows(self.obs))
        state = self.state_codec.decode_torch(rows(self.state))
        if self.discrete:
            packed = self.avail[idx, : T + 1]
            avail = torch.from_numpy(np.unpackbits(packed, axis=-1, count=self.n_actions, bitorder="little").view(bool))
            actions = rows(self.actions).to(torch.int64)
        else:
            avail = torch.zeros((len(idx), T + 1, self.n_agents, 0), dtype=torch.bool)
            actions = rows(self.actions).contiguous()
        lengths_t = torch.from_numpy(lengths)
        steps = torch.arange(T)
        mask = (steps[None, :] < lengths_t[:, None]).float()
        terminated = torch.zeros(len(idx), T)
        term_rows = np.flatnonzero(self.terminated[idx])
        if term_rows.size:
            terminated[torch.from_numpy(term_rows), torch.from_numpy(lengths[term_rows] - 1)] = 1.0
        return EpisodeBatch(
            obs=obs.to(dev),
            state=state.to(dev),
            avail=avail.to(dev),
            actions=actions.to(dev),
            reward=torch.from_numpy(self.reward[idx, :T].copy()).to(dev),
            terminated=terminated.to(dev),
            mask=mask.to(dev),
            lengths=lengths_t.to(dev),
            truncated=torch.from_numpy(self.truncated[idx].copy()).to(dev),
        )


class OnPolicyEpisodeBuffer(MultiAgentEpisodeBuffer):
    """The on-policy buffer of the actor-critics: a small ring whose training batch is the latest episodes.

    Same storage as :class:`MultiAgentEpisodeBuffer` (RIIT and DOP keep one of each: a large
    off-policy ring and this one). :meth:`latest` takes the ``k`` newest episodes with wrap-around
    (never the reference's fall-back to uniform sampling, docs/reference/algorithms.md §11.8).
    """

    def latest(self, k: int) -> EpisodeBatch:
        """The ``k`` most recently inserted episodes, oldest first."""
        return self.sample_latest(k)
