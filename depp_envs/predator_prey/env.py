"""Discrete Predator-Prey (DCG's stag hunt with joint capture) as a :class:`BatchedMultiAgentEnv`.

The rules are those of docs/reference/discrete_pp.md. All B copies are stepped together, by the
compiled kernels of :mod:`depp_envs.predator_prey.compiled` (numba): one loop over the copies for
the step and one for the observations, cut into blocks over several threads for big batches.

- the world of each copy is a padded class grid (see :mod:`depp_envs.predator_prey.tables`), all
  copies in one flat buffer, so that every position is one global index;
- each prey turn is one lookup in a precomputed outcome table keyed by the classes of its four
  neighbour cells, so capture, miscapture and the random move cost the same few operations;
- observations, state and available actions are written straight from the entity positions.

Frozen predators (with ``remove_frozen=True``) are parked on a wall cell outside the world whose
surroundings are all walls: their observation is zero and only ``stay`` is available without any
special case in the hot path. They are not dead: ``agent_alive`` stays True. Dead prey are parked
on another wall cell, out of everybody's sight.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces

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

    Every configuration key of docs/reference/discrete_pp.md §10 is a keyword argument with its default
    (pymarl2's ``stag_hunt.yaml``); ``preset`` picks one of the named miscapture punishments of §11
    (an explicit ``miscapture_punishment`` wins over the preset).

    Args:
        preset: ``"pymarl2"`` (default, punishment 0), ``"dcg_punish_1"`` (-1), ``"dcg_punish_1_25"``
            (-1.25), ``"dcg_punish_1_5"`` (-1.5), ``"pred_prey_punish"`` or ``"dcg_punish_2"`` (-2).
        world_shape, n_agents, n_stags, n_hare, agent_obs, capture_action, capture_action_conditions,
        capture_conditions, capture_freezes, capture_terminal, remove_frozen, miscapture_punishment,
        reward_stag, reward_hare, reward_collision, reward_time, episode_limit, p_stags_rest,
        p_hare_rest, prevent_cannibalism: the game (docs/reference/discrete_pp.md §10).
        max_cycles: PettingZoo alias of ``episode_limit`` (both given must agree).
        render_obs_windows: draw every active predator's observation window in ``render_rgb``.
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
        num_envs: int = 1,
        invalid_action: str = "raise",
        autoreset: bool = True,
        copy_outputs: bool = True,
        render_mode: str | None = None,
        **reference_keys: Any,
    ) -> None:
        unknown = check_reference_keys(reference_keys)
        check_unknown_kwargs(ENV_NAME, unknown, [*DEFAULTS, "preset", "max_cycles", "render_obs_windows", *REFERENCE_ONLY, *IGNORED_KEYS])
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
        self._displacement = np.array([1, Wp, -1, -Wp, 0, 0][: self.n_actions], dtype=np.int64)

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
        self._agent_class = np.array([T.PREDATOR] * 5 + ([T.CATCHER] if A == 6 else []), dtype=np.uint8)
        self._outcomes = T.prey_outcome_table(cfg, self._Wp)
        self._outcome_rewards = T.outcome_rewards(cfg)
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
        self._compiled_args: dict[str, Any] | None = None

    def _build_buffers(self) -> None:
        cfg = self.config
        B, N, P = self.num_envs, cfg.n_agents, cfg.n_prey
        L = self._L
        self._cls = np.zeros(B * L + 1, dtype=np.uint8)
        self._cls[: B * L] = np.tile(self._template, B)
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
        self._alive[:] = True

    #: attributes that are views of other buffers: rebuilt instead of pickled
    _VIEWS = ("_cls_grid",)

    def _build_views(self) -> None:
        self._cls_grid = self._cls[: self.num_envs * self._L].reshape(self.num_envs, self._rows, self._Wp)

    def __getstate__(self) -> dict[str, Any]:
        state = {k: v for k, v in self.__dict__.items() if k not in self._VIEWS}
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
        self._cls[cells[:, :N]] = T.PREDATOR
        self._cls[cells[:, N:]] = T.BLOCKER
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
                "step": compiled.settings(
                    compiled.STEP_SETTINGS,
                    row_width=self._Wp,
                    agent_draws=self._agent_draws,
                    first_direction_draw=self._direction_slice.start,
                    first_rest_draw=self._rest_slice.start,
                    dead_offset=self._dead_offset,
                    capture_action=bool(cfg.capture_action),
                    capture_freezes=bool(cfg.capture_freezes),
                    remove_frozen=bool(cfg.remove_frozen),
                    rest_enabled=self._rest_enabled,
                    freeze_class=T.CATCHER if cfg.capture_action else T.PREDATOR,
                    freeze_to=self._freeze_to,
                    capture_terminal=bool(cfg.capture_terminal),
                    reward_time=float(cfg.reward_time),
                    reward_collision=float(cfg.reward_collision),
                ),
                "view": compiled.settings(
                    compiled.VIEW_SETTINGS,
                    row_width=self._Wp,
                    pad_rows=self._py,
                    pad_cols=self._px,
                    radius_rows=self._ry,
                    radius_cols=self._rx,
                    remove_frozen=bool(cfg.remove_frozen),
                    has_catch=self.n_actions == 6,
                    height=self._H,
                    width=self._W,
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
            self._displacement, self._agent_class, args["rest"], args["step"],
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
            args["prey_channel"], self._base, self._move_code, self._avail_table, args["image_cell"], args["view"],
            self._obs.reshape(B, -1), self._state, self._avail.reshape(B, -1),
        )  # fmt: skip

    def _step_copies(self, actions: np.ndarray, invalid: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        u = _draw(self.random, self._draws_per_step)
        cfg = self.config
        reward, terminated = self._step_compiled(actions, u)
        info = {
            "prey_caught": self._caught_total.copy(),
            "miscaptures": self._misc_total.copy(),
            "frozen_agents": cfg.n_agents - self._active_count,
        }
        return reward, terminated, info

    # ------------------------------------------------------------------------------- observations
    def _write_observations(self, copies: np.ndarray | None) -> None:
        if copies is None:
            self._write_compiled(self._all_copies)
        else:
            self._write_compiled(np.asarray(copies, dtype=np.int64))
            self._alive[copies] = True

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
        """An ``(H * 32, W * 32, 3)`` uint8 picture of copy ``env_index`` (docs/reference/discrete_pp.md §12)."""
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
