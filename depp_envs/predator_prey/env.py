"""Discrete Predator-Prey (DCG's stag hunt with joint capture) as a :class:`BatchedMultiAgentEnv`.

The rules are those of ``shared/specs/discrete_pp.md``. All B copies are stepped together:

- the world of each copy is a padded class grid and a padded presence grid (see
  :mod:`depp_envs.predator_prey.tables`), all copies in one flat buffer each, so that every
  position is one global index and every read or write of a cell is one fancy-index operation
  over the copies;
- the sequential parts of a step (predators in a random order, then prey in a random order) are
  loops over the ``n_agents`` / ``n_prey`` turns, each turn vectorised over the copies;
- each prey turn is one lookup in a precomputed outcome table keyed by the classes of its four
  neighbour cells, so capture, miscapture and the random move cost the same few operations;
- the hot loops touch only the class grid; the presence grid is refreshed once per step from
  the entity positions, and observations are cut out of it through a strided window view, the
  state is a slice of it (no Python loop over copies).

For a handful of copies numpy's per-call overhead dominates, so up to ``SCALAR_MAX_COPIES``
copies the same rules run as plain Python over the same buffers, the same tables and the same
random draws (``kernel="python"``). With numba installed (the ``fast`` extra) the default is the
compiled kernel of :mod:`depp_envs.predator_prey.compiled` (``kernel="numba"``), one compiled loop
over the copies for the step and one for the observations. All kernels give identical
trajectories (tested).

Frozen predators (with ``remove_frozen=True``) are parked on a wall cell outside the world whose
surroundings are all walls: their observation is zero and only ``stay`` is available without any
special case in the hot path. They are not dead: ``agent_alive`` stays True. Dead prey are parked
on another wall cell, out of everybody's sight.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from numpy.lib.stride_tricks import as_strided

from depp_envs.core import threads
from depp_envs.core.batched import BatchedMultiAgentEnv, check_unknown_kwargs, resolve_episode_limit
from depp_envs.core.random import CopyStreams
from depp_envs.predator_prey import compiled
from depp_envs.predator_prey import tables as T
from depp_envs.predator_prey.config import (
    DEFAULTS,
    ENV_NAME,
    IGNORED_KEYS,
    PRESETS,
    REFERENCE_ONLY,
    DiscretePPConfig,
    build_config,
    check_reference_keys,
    resolve_preset,
)

_UNSET: Any = None

#: without numba, up to this many copies the rules run as plain Python loops (``kernel="auto"``)
SCALAR_MAX_COPIES = 8
KERNELS = ("auto", "numba", "numpy", "python")


def _draw(stream: CopyStreams, k: int) -> np.ndarray:
    """``[B, k]`` uniforms from every copy's stream (in blocks when k exceeds the stream block)."""
    if k <= stream.block:
        return stream.uniform(k)
    parts = []
    while k > 0:
        n = min(k, stream.block)
        parts.append(stream.uniform(n).copy())
        k -= n
    return np.concatenate(parts, axis=1)


def _draw_for(stream: CopyStreams, copies: np.ndarray, k: int) -> np.ndarray:
    """``[len(copies), k]`` uniforms from the listed copies' streams."""
    if k <= stream.block:
        return stream.uniform_for(copies, k)
    parts = []
    while k > 0:
        n = min(k, stream.block)
        parts.append(stream.uniform_for(copies, n))
        k -= n
    return np.concatenate(parts, axis=1)


class DiscretePredatorPrey(BatchedMultiAgentEnv):
    """B copies of Discrete Predator-Prey: 8 predators must catch stags in pairs on a 10 x 10 grid.

    Every configuration key of discrete_pp.md §10 is a keyword argument with the spec's default
    (pymarl2's ``stag_hunt.yaml``); ``preset`` picks one of the named miscapture punishments of §11
    (an explicit ``miscapture_punishment`` wins over the preset).

    Args:
        preset: ``"pymarl2"`` (default, punishment 0), ``"dcg_punish_1"`` (-1), ``"dcg_punish_1_25"``
            (-1.25), ``"dcg_punish_1_5"`` (-1.5), ``"pred_prey_punish"`` or ``"dcg_punish_2"`` (-2).
        world_shape, n_agents, n_stags, n_hare, agent_obs, capture_action, capture_action_conditions,
        capture_conditions, capture_freezes, capture_terminal, remove_frozen, miscapture_punishment,
        reward_stag, reward_hare, reward_collision, reward_time, episode_limit, p_stags_rest,
        p_hare_rest, prevent_cannibalism: the game (discrete_pp.md §10).
        max_cycles: PettingZoo alias of ``episode_limit`` (both given must agree).
        render_obs_windows: draw every active predator's observation window in ``render_rgb``.
        kernel: ``"auto"`` (default), ``"numba"``, ``"numpy"`` or ``"python"``; see below.
        num_envs, invalid_action, autoreset, copy_outputs, render_mode: see ``BatchedMultiAgentEnv``.
            With ``invalid_action="noop"`` an unavailable action is executed as ``stay``.
        **reference_keys: keys of the reference implementation outside our scope, accepted only at
            their default values (``toroidal=False``, ``observe_walls=False``, ...); ``seed`` is ignored.

    Read-only accessors (arrays with a leading copy axis, fresh on every call):
    ``predator_positions`` ``[B, n_agents, 2]`` (a frozen predator keeps the cell where it froze),
    ``prey_positions`` ``[B, n_prey, 2]`` (a dead prey keeps the cell where it was caught),
    ``prey_types`` ``[B, n_prey]`` (0 stag, 1 hare), ``prey_alive`` ``[B, n_prey]``,
    ``frozen`` ``[B, n_agents]``, ``grid`` ``[B, H, W, 3]`` uint8; ``step_count`` ``[B]`` is the base
    class's step counter.

    Attribute ``kernel`` (settable between steps): ``"auto"`` (default: the compiled numba kernel when
    numba is installed, the ``fast`` extra; otherwise plain Python for up to ``SCALAR_MAX_COPIES``
    copies and numpy beyond), ``"numba"``, ``"numpy"`` or ``"python"``; all give identical
    trajectories (tested). ``active_kernel`` says which one the next step runs.

    Info of every step (``[B]`` arrays): ``prey_caught`` and ``miscaptures`` (totals so far in the
    episode) and ``frozen_agents`` (predators frozen now), besides the base class's entries.
    """

    info_dtypes: ClassVar[dict[str, type]] = {"prey_caught": np.int64, "miscaptures": np.int64, "frozen_agents": np.int64}

    metadata = {"name": "discrete_pp_v0", "render_modes": ["human", "rgb_array"], "render_fps": 5, "is_parallelizable": True}
    env_name = ENV_NAME

    def __init__(
        self,
        *,
        preset: str | None = None,
        world_shape: tuple[int, int] | list[int] = DEFAULTS["world_shape"],
        n_agents: int = DEFAULTS["n_agents"],
        n_stags: int = DEFAULTS["n_stags"],
        n_hare: int = DEFAULTS["n_hare"],
        agent_obs: tuple[int, int] | list[int] = DEFAULTS["agent_obs"],
        capture_action: bool = DEFAULTS["capture_action"],
        capture_action_conditions: tuple[int, int] | list[int] = DEFAULTS["capture_action_conditions"],
        capture_conditions: tuple[int, int] | list[int] = DEFAULTS["capture_conditions"],
        capture_freezes: bool = DEFAULTS["capture_freezes"],
        capture_terminal: bool = DEFAULTS["capture_terminal"],
        remove_frozen: bool = DEFAULTS["remove_frozen"],
        miscapture_punishment: float | None = _UNSET,
        reward_stag: float = DEFAULTS["reward_stag"],
        reward_hare: float = DEFAULTS["reward_hare"],
        reward_collision: float = DEFAULTS["reward_collision"],
        reward_time: float = DEFAULTS["reward_time"],
        episode_limit: int | None = None,
        p_stags_rest: float = DEFAULTS["p_stags_rest"],
        p_hare_rest: float = DEFAULTS["p_hare_rest"],
        prevent_cannibalism: bool = DEFAULTS["prevent_cannibalism"],
        max_cycles: int | None = None,
        render_obs_windows: bool = False,
        kernel: str = "auto",
        num_envs: int = 1,
        invalid_action: str = "raise",
        autoreset: bool = True,
        copy_outputs: bool = True,
        render_mode: str | None = None,
        **reference_keys: Any,
    ) -> None:
        unknown = check_reference_keys(reference_keys)
        check_unknown_kwargs(
            ENV_NAME, unknown, [*DEFAULTS, "preset", "max_cycles", "render_obs_windows", "kernel", *REFERENCE_ONLY, *IGNORED_KEYS]
        )
        if kernel not in KERNELS:
            raise ValueError(f"{ENV_NAME}: kernel must be one of {KERNELS}, got {kernel!r}")
        fixed = resolve_preset(preset)
        if miscapture_punishment is None:
            miscapture_punishment = fixed["miscapture_punishment"]
        limit = resolve_episode_limit(episode_limit, max_cycles, default=DEFAULTS["episode_limit"], where=self.env_name)
        values = dict(
            world_shape=world_shape,
            n_agents=n_agents,
            n_stags=n_stags,
            n_hare=n_hare,
            agent_obs=agent_obs,
            capture_action=capture_action,
            capture_action_conditions=capture_action_conditions,
            capture_conditions=capture_conditions,
            capture_freezes=capture_freezes,
            capture_terminal=capture_terminal,
            remove_frozen=remove_frozen,
            miscapture_punishment=miscapture_punishment,
            reward_stag=reward_stag,
            reward_hare=reward_hare,
            reward_collision=reward_collision,
            reward_time=reward_time,
            p_stags_rest=p_stags_rest,
            p_hare_rest=p_hare_rest,
            prevent_cannibalism=prevent_cannibalism,
        )
        cfg = build_config(values, limit)
        self.config: DiscretePPConfig = cfg
        self.preset = "pymarl2" if preset is None else preset
        self.render_obs_windows = bool(render_obs_windows)
        H, W = cfg.world_shape
        ry, rx = cfg.agent_obs
        wy, wx = 2 * ry + 1, 2 * rx + 1
        n_actions = 6 if cfg.capture_action else 5
        super().__init__(
            num_envs=num_envs,
            possible_agents=[f"predator_{i}" for i in range(cfg.n_agents)],
            observation_space=spaces.Box(0.0, 1.0, (wy * wx * 3,), np.float32),
            action_space=spaces.Discrete(n_actions),
            state_space=spaces.Box(0.0, 1.0, (H * W * 3,), np.float32),
            episode_limit=limit,
            invalid_action=invalid_action,
            autoreset=autoreset,
            copy_outputs=copy_outputs,
            render_mode=render_mode,
        )
        self.kernel = kernel
        self._build_geometry()
        self._build_tables()
        self._build_buffers()

    # ------------------------------------------------------------------------------- setup
    def _build_geometry(self) -> None:
        cfg = self.config
        H, W = cfg.world_shape
        ry, rx = cfg.agent_obs
        self._H, self._W = H, W
        self._ry, self._rx = ry, rx
        self._wy, self._wx = 2 * ry + 1, 2 * rx + 1
        # padding of at least one wall cell, and enough for the observation window
        py, px = max(ry, 1), max(rx, 1)
        Hp, Wp = H + 2 * py, W + 2 * px
        extra = 2 * py + 4  # wall rows below the world holding the two parking cells
        self._py, self._px, self._Wp = py, px, Wp
        self._rows = Hp + extra
        L = self._rows * Wp
        self._L = L
        # local indices of the parking cells: frozen predators (its whole window is walls) and dead prey
        self._park = (Hp + py + 1) * Wp + Wp // 2
        self._prey_park = (Hp + 2 * py + 2) * Wp + Wp // 2
        B = self.num_envs
        self._base = np.arange(B, dtype=np.int64) * L
        self._park_g = self._base + self._park
        self._prey_park_g = self._base + self._prey_park
        self._scratch = B * L
        # interior index r * W + c  ->  local padded index
        rr, cc = np.divmod(np.arange(H * W), W)
        self._interior_to_local = ((rr + py) * Wp + (cc + px)).astype(np.int64)
        # static per-cell data: the class template (walls) and 2 * (bitmask of the moves that stay inside)
        local_code = np.zeros(L, dtype=np.uint8)
        template = np.full(L, T.WALL, dtype=np.uint8)
        for r in range(H):
            for c in range(W):
                bits = 0
                for d, (dr, dc) in enumerate(T.MOVES):
                    if 0 <= r + dr < H and 0 <= c + dc < W:
                        bits |= 1 << d
                local = (r + py) * Wp + (c + px)
                local_code[local] = 2 * bits
                template[local] = T.EMPTY
        self._move_code = np.concatenate([np.tile(local_code, B), np.zeros(1, dtype=np.uint8)])
        self._template = template
        self._neighbours = np.array([1, Wp, -1, -Wp], dtype=np.int64)
        self._displacement = np.array([1, Wp, -1, -Wp, 0, 0][: self.n_actions], dtype=np.int64)
        self._window_origin = ry * Wp + rx

    def _build_tables(self) -> None:
        cfg = self.config
        A, N, P = self.n_actions, cfg.n_agents, cfg.n_prey
        # available actions: row 2 * movebits + catch
        avail = np.zeros((32, A), dtype=bool)
        for bits in range(16):
            for catch in range(2):
                row = avail[2 * bits + catch]
                for d in range(4):
                    row[d] = bool(bits >> d & 1)
                row[T.STAY] = True
                if A == 6:
                    row[T.CATCH] = bool(catch)
        self._avail_table = avail
        self._stay_only_row = 0  # movebits 0, no catch: only stay
        # where the 4 orthogonal neighbours' stag / hare flags sit in a flattened observation window
        ry, rx, wx = self._ry, self._rx, self._wx
        self._window_has_neighbours = ry >= 1 and rx >= 1
        if self._window_has_neighbours:
            cells = [(ry, rx + 1), (ry + 1, rx), (ry, rx - 1), (ry - 1, rx)]
            self._neighbour_prey_slots = np.array([(i * wx + j) * 3 + ch for i, j in cells for ch in (1, 2)], dtype=np.int64)
        self._agent_class = np.array([T.PREDATOR] * 5 + ([T.CATCHER] if A == 6 else []), dtype=np.uint8)
        self._outcomes = T.prey_outcome_table(cfg, self._Wp)
        self._outcome_rewards = T.outcome_rewards(cfg)
        self._class_weights = T.class_weights()
        prey_types = np.array([T.STAG_TYPE] * cfg.n_stags + [T.HARE_TYPE] * cfg.n_hare, dtype=np.int64)
        self._prey_type_static = prey_types
        self._prey_type_offset = np.array([T.type_offset(t) for t in prey_types], dtype=np.int64)
        self._prey_channel = np.array([T.PREY_CHANNEL[t] for t in prey_types], dtype=np.int64)
        self._dead_offset = T.type_offset(T.DEAD_TYPE)
        self._rest = np.array([cfg.p_stags_rest if t == T.STAG_TYPE else cfg.p_hare_rest for t in prey_types])
        self._rest_enabled = bool(cfg.p_stags_rest > 0 or cfg.p_hare_rest > 0)
        self._freeze_to = T.EMPTY if cfg.remove_frozen else T.FROZEN
        # random draws per step: the two orders (one draw each from the permutation table, else one per entity),
        # one direction draw per prey, and one rest draw per prey when resting is possible
        self._agent_perms = T.permutation_table(N) if N <= T.MAX_TABLE_ORDER else None
        self._prey_perms = T.permutation_table(P) if P <= T.MAX_TABLE_ORDER else None
        self._agent_draws = 1 if self._agent_perms is not None else N
        self._prey_draws = 1 if self._prey_perms is not None else P
        d0 = self._agent_draws + self._prey_draws
        self._direction_slice = slice(d0, d0 + P)
        self._rest_slice = slice(d0 + P, d0 + 2 * P)
        self._draws_per_step = d0 + P + (P if self._rest_enabled else 0)
        self._scalar_tables: dict[str, Any] | None = None
        self._compiled_args: dict[str, Any] | None = None

    def _build_buffers(self) -> None:
        cfg = self.config
        B, N, P = self.num_envs, cfg.n_agents, cfg.n_prey
        L = self._L
        self._cls = np.zeros(B * L + 1, dtype=np.uint8)
        self._cls[: B * L] = np.tile(self._template, B)
        self._pres = np.zeros(3 * (B * L + 1), dtype=np.uint8)
        self._scratch3 = 3 * B * L
        self._marks = np.zeros(B * L + 1, dtype=np.uint8)  # cells whose predator froze this step
        self._flags = np.full((B, N + P), self._scratch3, dtype=np.int64)  # presence bytes set now
        self._build_views()
        # entity state
        self._pos = np.zeros((B, N), dtype=np.int64)
        self._frozen_at = np.zeros((B, N), dtype=np.int64)
        self._active = np.ones((B, N), dtype=bool)
        self._active_count = np.full(B, N, dtype=np.int64)
        self._prey_pos = np.zeros((B, P), dtype=np.int64)
        self._prey_last = np.zeros((B, P), dtype=np.int64)
        self._prey_alive = np.ones((B, P), dtype=bool)
        self._prey_offset = np.tile(self._prey_type_offset, (B, 1))
        self._prey_left = np.full(B, P, dtype=np.int64)
        self._caught_total = np.zeros(B, dtype=np.int64)
        self._misc_total = np.zeros(B, dtype=np.int64)
        self._fallback = np.full((B, N), T.STAY, dtype=np.int64)
        # step workspace
        self._agent_rows = (np.arange(B, dtype=np.int64) * N)[None, :]
        self._prey_rows = (np.arange(B, dtype=np.int64) * P)[None, :]
        self._order = np.empty((N, B), dtype=np.int64)
        self._moves = np.empty((2, N, B), dtype=np.int64)
        self._moved = np.empty((N, B), dtype=bool)
        self._order_prey = np.empty((P, B), dtype=np.int64)
        self._prey_cells = np.empty((P, 2, B), dtype=np.int64)
        self._prey_rows_out = np.empty((P, T.N_FIELDS, B), dtype=self._outcomes.dtype)
        self._lookup = np.empty(B, dtype=np.int64)
        self._class_pair = np.array([[T.EMPTY], [T.PREDATOR]], dtype=np.uint8)
        self._window_tl = np.empty((B, N), dtype=np.int64)
        self._alive[:] = True

    #: attributes that are views of other buffers: rebuilt instead of pickled
    _VIEWS = ("_cls_grid", "_pres_grid", "_interior", "_windows", "_obs_windows", "_state_grid")

    def _build_views(self) -> None:
        B, N, L = self.num_envs, self.config.n_agents, self._L
        H, W, py, px, Wp = self._H, self._W, self._py, self._px, self._Wp
        self._cls_grid = self._cls[: B * L].reshape(B, self._rows, Wp)
        self._pres_grid = self._pres[: 3 * B * L].reshape(B, self._rows, 3 * Wp)
        self._interior = self._pres_grid[:, py : py + H, 3 * px : 3 * (px + W)]
        span = (self._wy - 1) * Wp + (self._wx - 1)
        self._windows = as_strided(self._pres, shape=(B * L - span, self._wy, 3 * self._wx), strides=(3, 3 * Wp, 1), writeable=False)
        self._obs_windows = self._obs.reshape(B, N, self._wy, 3 * self._wx)
        self._state_grid = self._state.reshape(B, H, 3 * W)

    def __getstate__(self) -> dict[str, Any]:
        state = {k: v for k, v in self.__dict__.items() if k not in self._VIEWS}
        state["_scalar_tables"] = None
        state["_compiled_args"] = None
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._build_views()

    # ------------------------------------------------------------------------------- reset
    def _layout_cells(self, layout: Any) -> np.ndarray:
        """Validate a ``{"predators": [[r, c], ...], "stags": [...], "hares": [...]}`` layout -> interior indices."""
        cfg = self.config
        H, W = self._H, self._W
        if not isinstance(layout, dict):
            raise ValueError(f"{ENV_NAME}: options['layout'] must be a dict with keys 'predators', 'stags', 'hares', got {layout!r}")
        unknown = set(layout) - {"predators", "stags", "hares"}
        if unknown:
            raise ValueError(f"{ENV_NAME}: options['layout'] has unknown keys {sorted(unknown)}; allowed: predators, stags, hares")
        cells = []
        for key, count in (("predators", cfg.n_agents), ("stags", cfg.n_stags), ("hares", cfg.n_hare)):
            entries = layout.get(key, [] if count == 0 else None)
            if entries is None:
                raise ValueError(f"{ENV_NAME}: options['layout'] needs {count} cells under {key!r}")
            entries = list(entries)
            if len(entries) != count:
                raise ValueError(f"{ENV_NAME}: options['layout'][{key!r}] must list {count} cells (one per entity), got {len(entries)}")
            for entry in entries:
                arr = np.asarray(entry)
                if arr.shape != (2,) or arr.dtype.kind not in "iu":
                    raise ValueError(f"{ENV_NAME}: layout cell {entry!r} under {key!r} must be a pair of ints [row, col]")
                r, c = int(arr[0]), int(arr[1])
                if not (0 <= r < H and 0 <= c < W):
                    raise ValueError(f"{ENV_NAME}: layout cell [{r}, {c}] under {key!r} lies outside the {H} x {W} grid")
                cells.append(r * W + c)
        if len(set(cells)) != len(cells):
            raise ValueError(f"{ENV_NAME}: layout cells must be distinct (at most one entity per cell)")
        return np.array(cells, dtype=np.int64)

    def _reset_copies(self, copies: np.ndarray, options: dict[str, Any] | None) -> None:
        cfg = self.config
        N, P = cfg.n_agents, cfg.n_prey
        copies = np.asarray(copies, dtype=np.int64)
        C = copies.size
        layout = options.get("layout") if isinstance(options, dict) else None
        if layout is not None:
            interior = np.broadcast_to(self._layout_cells(layout), (C, N + P))
        else:
            # a uniformly random injective placement: the first N + P cells of a random permutation of
            # the cells, the same distribution as placing the entities one by one by rejection sampling
            u = _draw_for(self.reset_random, copies, self._H * self._W)
            interior = np.argsort(u, axis=1, kind="stable")[:, : N + P]
        cells = self._interior_to_local[interior] + self._base[copies][:, None]
        py, px, H, W = self._py, self._px, self._H, self._W
        self._cls_grid[copies, py : py + H, px : px + W] = T.EMPTY
        self._pres_grid[copies, py : py + H, 3 * px : 3 * (px + W)] = 0
        self._cls[cells[:, :N]] = T.PREDATOR
        self._cls[cells[:, N:]] = T.BLOCKER
        flags = np.concatenate([3 * cells[:, :N] + T.CH_PREDATOR, 3 * cells[:, N:] + self._prey_channel], axis=1)
        self._pres[flags] = 1
        self._flags[copies] = flags
        self._pos[copies] = cells[:, :N]
        self._frozen_at[copies] = cells[:, :N]
        self._active[copies] = True
        self._active_count[copies] = N
        self._prey_pos[copies] = cells[:, N:]
        self._prey_last[copies] = cells[:, N:]
        self._prey_alive[copies] = True
        self._prey_offset[copies] = self._prey_type_offset
        self._prey_left[copies] = P
        self._caught_total[copies] = 0
        self._misc_total[copies] = 0

    # ------------------------------------------------------------------------------- step
    def _fallback_actions(self) -> np.ndarray:
        return self._fallback

    @property
    def active_kernel(self) -> str:
        """The kernel the next step runs: ``"numba"``, ``"numpy"`` or ``"python"`` (``kernel`` resolved)."""
        kernel = self.kernel
        if kernel not in KERNELS:
            raise ValueError(f"{ENV_NAME}: kernel must be one of {KERNELS}, got {kernel!r}")
        if kernel == "auto":
            if compiled.AVAILABLE:
                return "numba"
            return "python" if self.num_envs <= SCALAR_MAX_COPIES else "numpy"
        if kernel == "numba" and not compiled.AVAILABLE:
            raise ValueError(f"{ENV_NAME}: kernel='numba' needs numba (pip install \"depp-marl[fast]\"); it is not installed")
        return kernel

    def _compiled_arguments(self) -> dict[str, Any]:
        """Constant arguments of the compiled kernels (built once per env)."""
        if self._compiled_args is None:
            cfg = self.config
            N, P = cfg.n_agents, cfg.n_prey
            self._compiled_args = {
                "agent_perms": self._agent_perms if self._agent_perms is not None else np.zeros((0, N), dtype=np.uint8),
                "prey_perms": self._prey_perms if self._prey_perms is not None else np.zeros((0, P), dtype=np.uint8),
                "outcome_reward": np.ascontiguousarray(self._outcome_rewards[0]),
                "outcome_misc": self._outcome_rewards[1].astype(np.int64),
                "step_ints": np.array(
                    [
                        self._Wp,
                        self._agent_draws,
                        self._direction_slice.start,
                        self._rest_slice.start,
                        self._dead_offset,
                        int(cfg.capture_action),
                        int(cfg.capture_freezes),
                        int(cfg.remove_frozen),
                        int(self._rest_enabled),
                        T.CATCHER if cfg.capture_action else T.PREDATOR,
                        self._freeze_to,
                        int(cfg.capture_terminal),
                    ],
                    dtype=np.int64,
                ),  # fmt: skip
                "step_floats": np.array([cfg.reward_time, cfg.reward_collision], dtype=np.float64),
                "view_ints": np.array(
                    [self._Wp, self._py, self._px, self._ry, self._rx, int(cfg.remove_frozen), int(self.n_actions == 6), self._H, self._W],
                    dtype=np.int64,
                ),
                "image_cell": self._image_cells(),
                "rest": np.asarray(self._rest, dtype=np.float64),
                "prey_channel": self._prey_channel.astype(np.int64),
            }
        return self._compiled_args

    def _image_cells(self) -> np.ndarray:
        """For every cell of a copy's padded grid, its cell in the compiled kernel's one-hot image (0 outside the world)."""
        H, W, ry, rx = self._H, self._W, self._ry, self._rx
        gw = W + 2 * rx + 2
        out = np.zeros(self._L, dtype=np.int64)
        rr, cc = np.divmod(np.arange(H * W), W)
        out[self._interior_to_local] = (ry + 1 + rr) * gw + (rx + 1 + cc)
        return out

    def _step_compiled(self, actions: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One step of every copy in the compiled kernel: ``(reward, terminated)``."""
        args = self._compiled_arguments()
        reward = np.empty(self.num_envs, dtype=np.float64)
        caught_step = np.empty(self.num_envs, dtype=np.int64)
        terminated = np.empty(self.num_envs, dtype=bool)
        threads.run_kernel(
            compiled.step_copies, compiled.step_copies_threaded, self.num_envs, compiled.THREADED_MIN_COPIES,
            actions, u, self._cls, self._pos, self._active, self._active_count, self._frozen_at,
            self._prey_pos, self._prey_last, self._prey_alive, self._prey_offset, self._prey_left,
            self._caught_total, self._misc_total, self._park_g, self._prey_park_g, self._outcomes,
            args["outcome_reward"], args["outcome_misc"], args["agent_perms"], args["prey_perms"],
            self._displacement, self._agent_class, args["rest"], args["step_ints"], args["step_floats"],
            reward, caught_step, terminated,
        )  # fmt: skip
        self._caught_step = caught_step
        return reward, terminated

    def _write_compiled(self, copies: np.ndarray) -> None:
        args = self._compiled_arguments()
        B = self.num_envs
        threads.run_kernel(
            compiled.write_views, compiled.write_views_threaded, copies.shape[0], compiled.THREADED_MIN_COPIES,
            copies, self._pos, self._active, self._frozen_at, self._prey_pos, self._prey_alive,
            args["prey_channel"], self._base, self._move_code, self._avail_table, args["image_cell"], args["view_ints"],
            self._obs.reshape(B, -1), self._state, self._avail.reshape(B, -1),
        )  # fmt: skip

    def _orders(self, u: np.ndarray, column: int, count: int, perms: np.ndarray | None, rows: np.ndarray, out: np.ndarray) -> None:
        """Write ``[count, B]`` global row indices of a fresh uniformly random order of ``count`` entities per copy."""
        if perms is not None:
            order = perms[(u[:, column] * perms.shape[0]).astype(np.int64)]
        else:
            order = np.argsort(u[:, column : column + count], axis=1, kind="stable")
        np.add(order.T, rows, out=out)

    def _step_copies(self, actions: np.ndarray, invalid: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        u = _draw(self.random, self._draws_per_step)
        kernel = self.active_kernel
        cfg = self.config
        if kernel == "numba":
            reward, terminated = self._step_compiled(actions, u)
        else:
            reward = self._step_python(actions, u) if kernel == "python" else self._step_numpy(actions, u)
            terminated = (self._prey_left == 0) | (self._active_count == 0)
            if cfg.capture_terminal:
                terminated |= self._caught_step > 0
        info = {
            "prey_caught": self._caught_total.copy(),
            "miscaptures": self._misc_total.copy(),
            "frozen_agents": cfg.n_agents - self._active_count,
        }
        return reward, terminated, info

    def _step_numpy(self, actions: np.ndarray, u: np.ndarray) -> np.ndarray:
        """One step of every copy, each turn vectorised over the copies."""
        cfg = self.config
        N, P = cfg.n_agents, cfg.n_prey
        cls = self._cls
        scratch = self._scratch

        # 0. active predators write their class: catchers are marked for the prey's capture test
        if cfg.capture_action:
            cls[np.where(self._active, self._pos, scratch)] = self._agent_class[actions]

        # 1. predators move one after another, in a fresh random order per copy
        order = self._order
        self._orders(u, 0, N, self._agent_perms, self._agent_rows, order)
        moves, moved = self._moves, self._moved
        np.take(self._pos.reshape(-1), order, out=moves[0])
        np.add(moves[0], self._displacement[np.take(actions.reshape(-1), order)], out=moves[1])
        class_pair = self._class_pair
        for k in range(N):
            np.equal(cls[moves[1, k]], T.EMPTY, out=moved[k])
            # a mover empties its cell and fills its target; a blocked predator writes to the scratch cell
            cls[np.where(moved[k], moves[:, k], scratch)] = class_pair
        self._pos.reshape(-1)[order] = np.where(moved, moves[1], moves[0])

        # 2. prey take their turns one after another, in a fresh random order per copy
        order_prey = self._order_prey
        self._orders(u, self._agent_draws, P, self._prey_perms, self._prey_rows, order_prey)
        cells = self._prey_cells
        np.take(self._prey_pos.reshape(-1), order_prey, out=cells[:, 0])
        neighbours = cells[:, 0, :, None] + self._neighbours
        lookup_base = (u[:, self._direction_slice].T * T.DRAWS).astype(np.int64)
        if self._rest_enabled:
            rest = np.less(u[:, self._rest_slice].T, np.take(self._rest, order_prey % P))
            lookup_base[rest] = T.REST_COLUMN
        lookup_base <<= 8
        lookup_base += np.take(self._prey_offset.reshape(-1), order_prey)
        outcomes, rows, lookup, weights = self._outcomes, self._prey_rows_out, self._lookup, self._class_weights
        freezes, catch_action = cfg.capture_freezes, cfg.capture_action
        any_caught = False
        for k in range(P):
            np.add(np.matmul(cls[neighbours[k]], weights), lookup_base[k], out=lookup)
            row = rows[k]
            np.take(outcomes, lookup, axis=1, out=row, mode="clip")
            pair = cells[k]
            np.add(pair[0], row[T.F_DISPLACEMENT], out=pair[1])
            cls[pair] = row[T.F_ZERO : T.F_DISPLACEMENT]
            captured = row[T.F_CAPTURED]
            if captured.any():
                any_caught = True
                if freezes:
                    # every adjacent catcher (every adjacent active predator without a catch action) freezes
                    around = neighbours[k][np.flatnonzero(captured)]
                    hit = around[cls[around] == (T.CATCHER if catch_action else T.PREDATOR)]
                    cls[hit] = self._freeze_to
                    self._marks[hit] = 1
        reward_misc = np.take(self._outcome_rewards, rows[:, T.F_OUTCOME], axis=1).sum(axis=1)
        reward = reward_misc[0]
        if cfg.reward_time:
            reward += cfg.reward_time
        if cfg.reward_collision:
            reward += cfg.reward_collision * (self._active_count - moved.sum(axis=0))
        self._misc_total += reward_misc[1].astype(np.int64)
        new_prey = cells[:, 1]
        if any_caught:
            captured = rows[:, T.F_CAPTURED].astype(bool)
            self._caught_step = captured.sum(axis=0)
            new_prey = np.where(captured, self._prey_park_g, new_prey)
            index = order_prey[captured]
            self._prey_last.reshape(-1)[index] = cells[:, 0][captured]
            self._prey_alive.reshape(-1)[index] = False
            self._prey_offset.reshape(-1)[index] = self._dead_offset
            self._caught_total += self._caught_step
            self._prey_left -= self._caught_step
            self._detect_frozen()
        else:
            self._caught_step = 0
        self._prey_pos.reshape(-1)[order_prey] = new_prey
        return reward

    def _detect_frozen(self) -> None:
        """After a capture: the active predators on marked cells froze (then the marks are cleared)."""
        marked = self._marks[self._pos] != 0
        self._marks[self._pos] = 0
        newly = self._active & marked
        if not newly.any():
            return
        self._active &= ~newly
        self._active_count -= newly.sum(axis=1)
        self._frozen_at[newly] = self._pos[newly]
        if self.config.remove_frozen:
            self._pos[newly] = np.broadcast_to(self._park_g[:, None], self._pos.shape)[newly]

    # ------------------------------------------------------------------------------- python kernel
    def _python_tables(self) -> dict[str, Any]:
        if self._scalar_tables is None:
            self._scalar_tables = {
                "outcomes": [tuple(r) for r in self._outcomes.T.tolist()],
                "rewards": self._outcome_rewards[0].tolist(),
                "misc": [int(v) for v in self._outcome_rewards[1].tolist()],
                "agent_perms": None if self._agent_perms is None else self._agent_perms.tolist(),
                "prey_perms": None if self._prey_perms is None else self._prey_perms.tolist(),
                "displacement": self._displacement.tolist(),
                "agent_class": self._agent_class.tolist(),
                "rest": self._rest.tolist(),
            }
        return self._scalar_tables

    def _step_python(self, actions: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The same step as :meth:`_step_numpy`, copy by copy in plain Python (fast for a few copies)."""
        cfg = self.config
        tab = self._python_tables()
        N, P, B = cfg.n_agents, cfg.n_prey, self.num_envs
        Wp = self._Wp
        cls = memoryview(self._cls)
        outcomes, rewards, misc_of = tab["outcomes"], tab["rewards"], tab["misc"]
        disp, agent_class = tab["displacement"], tab["agent_class"]
        agent_perms, prey_perms, rest_p = tab["agent_perms"], tab["prey_perms"], tab["rest"]
        freezes, freeze_to = cfg.capture_freezes, self._freeze_to
        freeze_class = T.CATCHER if cfg.capture_action else T.PREDATOR
        rest_enabled = self._rest_enabled
        d0, r0 = self._direction_slice.start, self._rest_slice.start
        a_draws = self._agent_draws
        reward = np.zeros(B, dtype=np.float64)
        caught_step = np.zeros(B, dtype=np.int64)
        all_actions, all_u = actions.tolist(), u.tolist()
        all_pos, all_active = self._pos.tolist(), self._active.tolist()
        all_prey, all_offset = self._prey_pos.tolist(), self._prey_offset.tolist()
        for b in range(B):
            act, ub, pos, active, prey, offset = all_actions[b], all_u[b], all_pos[b], all_active[b], all_prey[b], all_offset[b]
            if cfg.capture_action:
                for i in range(N):
                    if active[i]:
                        cls[pos[i]] = agent_class[act[i]]
            if agent_perms is not None:
                order = agent_perms[int(ub[0] * len(agent_perms))]
            else:
                order = sorted(range(N), key=ub.__getitem__)
            moved = 0
            for i in order:
                p = pos[i]
                t = p + disp[act[i]]
                if cls[t] == 0:
                    cls[p] = 0
                    cls[t] = 2
                    pos[i] = t
                    moved += 1
            if prey_perms is not None:
                prey_order = prey_perms[int(ub[a_draws] * len(prey_perms))]
            else:
                prey_order = sorted(range(P), key=ub[a_draws : a_draws + P].__getitem__)
            r = 0.0
            n_misc = 0
            caught = []
            hits: set[int] = set()
            for k, j in enumerate(prey_order):
                q = prey[j]
                draw = int(ub[d0 + k] * 12)
                if rest_enabled and ub[r0 + k] < rest_p[j]:
                    draw = 12
                key = cls[q + 1] + 4 * cls[q + Wp] + 16 * cls[q - 1] + 64 * cls[q - Wp]
                row = outcomes[offset[j] + (draw << 8) + key]
                new = q + row[2]
                cls[q] = 0
                cls[new] = row[1]
                r += rewards[row[4]]
                n_misc += misc_of[row[4]]
                if row[3]:
                    caught.append((j, q))
                    if freezes:
                        for nb in (q + 1, q + Wp, q - 1, q - Wp):
                            if cls[nb] == freeze_class:
                                cls[nb] = freeze_to
                                hits.add(nb)
                else:
                    prey[j] = new
            if cfg.reward_time:
                r += cfg.reward_time
            if cfg.reward_collision:
                r += cfg.reward_collision * (int(self._active_count[b]) - moved)
            reward[b] = r
            self._misc_total[b] += n_misc
            self._pos[b] = pos
            if caught:
                park, prey_park = int(self._park_g[b]), int(self._prey_park_g[b])
                for j, q in caught:
                    prey[j] = prey_park
                    self._prey_last[b, j] = q
                    self._prey_alive[b, j] = False
                    self._prey_offset[b, j] = self._dead_offset
                caught_step[b] = len(caught)
                self._caught_total[b] += len(caught)
                self._prey_left[b] -= len(caught)
                newly = [i for i in range(N) if active[i] and pos[i] in hits]
                if newly:
                    self._active[b, newly] = False
                    self._active_count[b] -= len(newly)
                    self._frozen_at[b, newly] = [pos[i] for i in newly]
                    if cfg.remove_frozen:
                        self._pos[b, newly] = park
            self._prey_pos[b] = prey
        self._caught_step = caught_step
        return reward

    # ------------------------------------------------------------------------------- observations
    def _write_observations(self, copies: np.ndarray | None) -> None:
        cfg = self.config
        if self.active_kernel == "numba":
            if copies is None:
                self._write_compiled(self._all_copies)
            else:
                self._write_compiled(np.asarray(copies, dtype=np.int64))
                self._alive[copies] = True
            return
        if copies is None:
            self._refresh_presence()
            np.copyto(self._state_grid, self._interior)  # while the presence grid is hot in the cache
            pos = self._pos
            windows = self._windows[np.subtract(pos, self._window_origin, out=self._window_tl)]
            np.copyto(self._obs_windows, windows)
            code = self._move_code[pos]
            code += self._catch_available(windows, pos)
            if not cfg.remove_frozen:
                code[~self._active] = self._stay_only_row
                self._mark_frozen_in_state(None)
            np.take(self._avail_table, code, axis=0, out=self._avail)
            return
        pos = self._pos[copies]
        windows = self._windows[pos - self._window_origin]
        self._obs_windows[copies] = windows
        self._state_grid[copies] = self._interior[copies]
        code = self._move_code[pos] + self._catch_available(windows, pos)
        if not cfg.remove_frozen:
            code[~self._active[copies]] = self._stay_only_row
            self._mark_frozen_in_state(copies)
        self._avail[copies] = self._avail_table[code]
        self._alive[copies] = True

    def _refresh_presence(self) -> None:
        """Clear the presence flags of the last refresh and set those of the current positions."""
        pres, flags, N = self._pres, self._flags, self.config.n_agents
        pres[flags] = 0
        np.copyto(flags[:, :N], np.where(self._active, 3 * self._pos, self._scratch3))
        np.multiply(self._prey_pos, 3, out=flags[:, N:])
        flags[:, N:] += self._prey_channel
        pres[flags] = 1

    def _catch_available(self, windows: np.ndarray, pos: np.ndarray) -> np.ndarray:
        """1 where a live prey occupies one of the 4 orthogonal neighbours (0 without a catch action)."""
        if self.n_actions < 6:
            return np.zeros(pos.shape, dtype=np.uint8)
        if self._window_has_neighbours:
            flat = windows.reshape(*pos.shape, -1)
            return flat[..., self._neighbour_prey_slots].any(axis=-1).view(np.uint8)
        around = 3 * (pos[..., None] + self._neighbours)
        return ((self._pres[around + T.CH_STAG] | self._pres[around + T.CH_HARE]) != 0).any(axis=-1).view(np.uint8)

    def _mark_frozen_in_state(self, copies: np.ndarray | None) -> None:
        """With remove_frozen=False frozen predators stay in the state's predator channel."""
        frozen = ~self._active if copies is None else ~self._active[copies]
        if not frozen.any():
            return
        rows = np.arange(self.num_envs) if copies is None else np.asarray(copies)
        b, n = np.nonzero(frozen)
        local = self._frozen_at[rows[b], n] - self._base[rows[b]]
        r, c = np.divmod(local, self._Wp)
        self._state_grid[rows[b], r - self._py, 3 * (c - self._px) + T.CH_PREDATOR] = 1.0

    # ------------------------------------------------------------------------------- accessors
    def _decode(self, global_cells: np.ndarray) -> np.ndarray:
        local = global_cells - self._base.reshape((-1,) + (1,) * (global_cells.ndim - 1))
        r, c = np.divmod(local, self._Wp)
        return np.stack([r - self._py, c - self._px], axis=-1).astype(np.int64)

    @property
    def predator_positions(self) -> np.ndarray:
        """``[B, n_agents, 2]`` (row, col) of every predator; frozen ones keep the cell where they froze."""
        return self._decode(np.where(self._active, self._pos, self._frozen_at))

    @property
    def prey_positions(self) -> np.ndarray:
        """``[B, n_prey, 2]`` (row, col) of every prey (stags first); dead ones keep the cell where they were caught."""
        return self._decode(np.where(self._prey_alive, self._prey_pos, self._prey_last))

    @property
    def prey_types(self) -> np.ndarray:
        """``[B, n_prey]`` prey types: 0 stag, 1 hare."""
        return np.tile(self._prey_type_static, (self.num_envs, 1))

    @property
    def prey_alive(self) -> np.ndarray:
        """``[B, n_prey]`` bool, False once a prey was caught."""
        return self._prey_alive.copy()

    @property
    def frozen(self) -> np.ndarray:
        """``[B, n_agents]`` bool, True for frozen predators (they stay in the episode, stay-only)."""
        return ~self._active

    @property
    def grid(self) -> np.ndarray:
        """``[B, H, W, 3]`` uint8 occupancy grid (channels: predators on the grid, stags, hares)."""
        B = self.num_envs
        grid = np.zeros((B, self._H, self._W, 3), dtype=np.uint8)
        on_grid = self._active if self.config.remove_frozen else np.ones_like(self._active)
        b, n = np.nonzero(on_grid)
        rc = self.predator_positions[b, n]
        grid[b, rc[:, 0], rc[:, 1], T.CH_PREDATOR] = 1
        b, j = np.nonzero(self._prey_alive)
        rc = self.prey_positions[b, j]
        grid[b, rc[:, 0], rc[:, 1], self._prey_channel[j]] = 1
        return grid

    # ------------------------------------------------------------------------------- rendering
    def render_rgb(self, env_index: int = 0) -> np.ndarray:
        """An ``(H * 32, W * 32, 3)`` uint8 picture of copy ``env_index`` (discrete_pp.md §12)."""
        from depp_envs.predator_prey.render import draw_world

        if not 0 <= env_index < self.num_envs:
            raise ValueError(f"{ENV_NAME}: env_index must be in [0, {self.num_envs}), got {env_index}")
        return draw_world(
            self.config,
            predators=self.predator_positions[env_index],
            frozen=~self._active[env_index],
            prey=self.prey_positions[env_index],
            prey_types=self._prey_type_static,
            prey_alive=self._prey_alive[env_index],
            show_windows=self.render_obs_windows,
        )

    def __repr__(self) -> str:
        punishment = self.config.miscapture_punishment
        return f"DiscretePredatorPrey(num_envs={self.num_envs}, preset={self.preset!r}, miscapture_punishment={punishment})"


__all__ = ["PRESETS", "DiscretePredatorPrey"]
