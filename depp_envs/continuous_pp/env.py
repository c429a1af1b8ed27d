"""Continuous Predator-Prey (FACMAC 3a / 6a / 9a) as a :class:`BatchedMultiAgentEnv`.

The rules are in ``docs/reference/continuous_pp.md``: N learning predators chase M scripted prey among L
immovable landmarks on an unbounded plane; 2-D force actions; contact forces between every pair
of entities; a heuristic prey that flees to the best of S sampled points; partial observations
within a view radius of 1.5; a team reward of 10 per overlapping (predator, prey) pair per step;
episodes of 25 steps that always end by truncation.

One step (docs/reference/continuous_pp.md §2): predator forces from the actions, prey forces from the heuristic (positions
at the start of the step), contact forces, semi-implicit integration, then observations, state
and reward from the new positions.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from depp_envs.continuous_pp.physics import (
    CATCH_DISTANCE,
    PREDATOR_ACCEL,
    ParticleWorld,
    balanced_chunk,
)
from depp_envs.continuous_pp.prey import HeuristicPrey
from depp_envs.continuous_pp.streams import block_for
from depp_envs.core.batched import BatchedMultiAgentEnv, check_unknown_kwargs, resolve_episode_limit
from depp_envs.core.checks import check_bool, check_int, check_real
from depp_envs.core.random import CopyStreams

#: scenario -> (predators, prey, landmarks), docs/reference/continuous_pp.md §1
SCENARIOS: dict[str, tuple[int, int, int]] = {"3a": (3, 1, 2), "6a": (6, 2, 4), "9a": (9, 3, 6)}
ACTION_MODES = ("continuous", "discrete")
SCORE_FUNCTIONS = ("min",)
EPISODE_LIMIT = 25
VIEW_RADIUS = 1.5
PREY_SAMPLES = 100
CATCH_REWARD = 10.0
#: discrete mode (docs/reference/continuous_pp.md §7): 0 no-op, 1 -x, 2 +x, 3 -y, 4 +y, each times the accel 3.0
DISCRETE_DIRECTIONS = np.array([[0.0, 0.0], [-1.0, 0.0], [1.0, 0.0], [0.0, -1.0], [0.0, 1.0]], dtype=np.float64)
#: reset distributions (docs/reference/continuous_pp.md §3): agents U(-1, 1), landmarks U(-0.9, 0.9) per coordinate
AGENT_SPAWN = 1.0
LANDMARK_SPAWN = 0.9

#: (predator, entity, copy) elements per observation work array (cache blocking)
OBS_CHUNK_ELEMENTS = 1 << 16

_CONFIG_KEYS = [
    "scenario", "n_predators", "n_prey", "n_landmarks", "agent_view_radius", "score_function", "prey_samples",
    "episode_limit", "max_cycles", "action_mode", "partial_obs", "state_mode", "render_view_radius",
    "num_envs", "invalid_action", "autoreset", "copy_outputs", "clip_actions", "render_mode",
]  # fmt: skip
_LAYOUT_KEYS = ("predators", "prey", "landmarks", "predator_velocities", "prey_velocities")


def _count(name: str, value: Any, minimum: int) -> int:
    return check_int("continuous_pp", name, value, minimum=minimum)


def catch_reward(distances: np.ndarray, axis: int | tuple[int, ...] | None = None) -> np.ndarray:
    """Team reward from (prey, predator) centre distances: 10 per pair closer than 0.125 (docs/reference/continuous_pp.md §9).

    The comparison is strict: 0.1249 counts, 0.125 and 0.1251 do not. The count runs over
    ``axis`` (all axes by default); the result is float64.
    """
    hits = np.count_nonzero(np.asarray(distances) < CATCH_DISTANCE, axis=axis)
    return CATCH_REWARD * np.asarray(hits, dtype=np.float64)


def _transpose_into(dst: np.ndarray, src: np.ndarray, rows: int = 1024, cols: int = 32) -> None:
    """``dst[B, K] = src[K, B].T`` in cache-sized tiles (a plain transposed copy thrashes for large K)."""
    B, K = dst.shape
    for c0 in range(0, K, cols):
        c1 = min(K, c0 + cols)
        for r0 in range(0, B, rows):
            r1 = min(B, r0 + rows)
            dst[r0:r1, c0:c1] = src[c0:c1, r0:r1].T


class ContinuousPredatorPrey(BatchedMultiAgentEnv):
    """B copies of FACMAC's continuous predator-prey with the heuristic prey (docs/reference/continuous_pp.md).

    Args:
        scenario: ``"3a"`` (default), ``"6a"`` or ``"9a"``: 3/6/9 predators, 1/2/3 prey, 2/4/6 landmarks.
        n_predators, n_prey, n_landmarks: override the scenario's counts (>= 1, >= 1, >= 0).
        agent_view_radius: inclusive observation radius (default 1.5).
        score_function: ``"min"`` (the only one implemented; ``"sum"`` raises).
        prey_samples: candidate points per prey per step (default 100).
        episode_limit / max_cycles: steps per episode (default 25; aliases, must agree if both given).
        action_mode: ``"continuous"`` (``Box(-1, 1, (2,))`` force per predator, times 3.0) or
            ``"discrete"`` (``Discrete(5)``: no-op, -x, +x, -y, +y unit forces times 3.0; an extension,
            results not comparable with FACMAC's).
        partial_obs: must be True (the reference's False hides everything).
        state_mode: accepted for compatibility with the reference config; only ``"all"``.
        render_view_radius: draw each predator's view circle in the rendered frames.
        num_envs, invalid_action, autoreset, copy_outputs, render_mode: see ``BatchedMultiAgentEnv``.
        clip_actions: continuous mode: clip out-of-range actions to [-1, 1] instead of refusing them.

    Reset options: ``{"layout": {...}}`` places entities by hand (tests, demos) after the random
    draw: any of ``"predators"``, ``"prey"``, ``"landmarks"`` (positions) and
    ``"predator_velocities"``, ``"prey_velocities"``, each ``(n, 2)`` (all copies) or ``(B, n, 2)``.

    Read-only views for scripted policies, renderers and tests: ``positions`` and ``velocities``
    ``[B, E, 2]`` (predators, prey, landmarks), ``prey_forces`` ``[B, M, 2]`` (the last step's).
    """

    metadata = {"name": "continuous_pp_v0", "render_modes": ["human", "rgb_array"], "render_fps": 10}
    env_name = "continuous_pp"

    def __init__(
        self,
        scenario: str = "3a",
        *,
        n_predators: int | None = None,
        n_prey: int | None = None,
        n_landmarks: int | None = None,
        agent_view_radius: float = VIEW_RADIUS,
        score_function: str = "min",
        prey_samples: int = PREY_SAMPLES,
        episode_limit: int | None = None,
        max_cycles: int | None = None,
        action_mode: str = "continuous",
        partial_obs: bool = True,
        state_mode: str = "all",
        render_view_radius: bool = False,
        num_envs: int = 1,
        invalid_action: str = "raise",
        autoreset: bool = True,
        copy_outputs: bool = True,
        clip_actions: bool = False,
        render_mode: str | None = None,
        **unknown: Any,
    ) -> None:
        check_unknown_kwargs(self.env_name, unknown, _CONFIG_KEYS)
        if not isinstance(scenario, str) or scenario not in SCENARIOS:
            raise ValueError(f"continuous_pp: scenario must be one of {sorted(SCENARIOS)}, got {scenario!r}")
        base_n, base_m, base_l = SCENARIOS[scenario]
        N = _count("n_predators", base_n if n_predators is None else n_predators, 1)
        M = _count("n_prey", base_m if n_prey is None else n_prey, 1)
        L = _count("n_landmarks", base_l if n_landmarks is None else n_landmarks, 0)
        S = _count("prey_samples", prey_samples, 1)
        if action_mode not in ACTION_MODES:
            raise ValueError(f"continuous_pp: action_mode must be one of {ACTION_MODES}, got {action_mode!r}")
        if score_function not in SCORE_FUNCTIONS:
            raise ValueError(
                f"continuous_pp: score_function must be one of {SCORE_FUNCTIONS}, got {score_function!r} "
                "(the reference's 'sum' variant is not implemented)"
            )
        if partial_obs is not True:
            raise ValueError(f"continuous_pp: partial_obs must be True (only partial observability is supported), got {partial_obs!r}")
        if state_mode != "all":
            raise ValueError(f"continuous_pp: state_mode is accepted for compatibility and must be 'all', got {state_mode!r}")
        view_radius = check_real(self.env_name, "agent_view_radius", agent_view_radius, minimum=0.0)
        render_view_radius = check_bool(self.env_name, "render_view_radius", render_view_radius)
        limit = resolve_episode_limit(episode_limit, max_cycles, default=EPISODE_LIMIT, where=self.env_name)

        self.scenario = scenario
        self.n_predators, self.n_prey, self.n_landmarks = N, M, L
        self.n_entities = N + M + L
        self.agent_view_radius = view_radius
        self.score_function = score_function
        self.prey_samples = S
        self.action_mode = action_mode
        self.render_view_radius = render_view_radius
        A = N + M
        self._n_targets = L + A - 1  # relative-position entries per observation
        obs_dim = 4 + 2 * L + 2 * (A - 1) + 2 * M
        if action_mode == "continuous":
            action_space: spaces.Space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        else:
            action_space = spaces.Discrete(len(DISCRETE_DIRECTIONS))
        super().__init__(
            num_envs=num_envs,
            possible_agents=[f"predator_{i}" for i in range(N)],
            observation_space=spaces.Box(-np.inf, np.inf, (obs_dim,), np.float32),
            action_space=action_space,
            state_space=spaces.Box(-np.inf, np.inf, (N * obs_dim,), np.float32),
            episode_limit=limit,
            invalid_action=invalid_action,
            autoreset=autoreset,
            copy_outputs=copy_outputs,
            clip_actions=clip_actions,
            render_mode=render_mode,
        )
        B = self.num_envs
        # streams whose blocks hold whole draws, so nothing is discarded (see streams.py)
        self._reset_draw = 2 * self.n_entities
        self.random = CopyStreams(B, block=block_for(B, 2 * M * S), dtype=np.float32)
        self.reset_random = CopyStreams(B, block=block_for(B, self._reset_draw, max_draws=8))

        self.world = ParticleWorld(B, N, M, L)
        self.prey = HeuristicPrey(B, N, M, S)
        E = self.n_entities
        # entity-major work buffers (see physics.py): prey-minus-predator vectors [2, M, N, B]
        self._pp_delta = np.zeros((2, M, N, B), dtype=np.float64)
        self._pp_dist = np.zeros((M, N, B), dtype=np.float64)
        self._pp_fresh = False
        self._prey_force = np.zeros((2, M, B), dtype=np.float64)
        self._force = np.zeros((2, A, B), dtype=np.float64)
        # observation geometry, per chunk of copies: rel[:, i, e] = p_e - p_i for predator i, entity e
        self._obs_chunk = c = balanced_chunk(B, OBS_CHUNK_ELEMENTS // (N * E))
        self._rel = np.zeros((2, N, E, c), dtype=np.float64)
        self._rel_dist = np.zeros((N, E, c), dtype=np.float64)
        self._rel_tmp = np.zeros((N, E, c), dtype=np.float64)
        self._visible = np.zeros((N, E, c), dtype=bool)
        # "other agents" slot t of predator i is agent t (t < i) or agent t + 1 (t >= i)
        self._before_self = (np.arange(A - 1)[None, :] < np.arange(N)[:, None])[:, :, None]
        self._obs_t = np.zeros((N, obs_dim, c), dtype=np.float32)  # feature-major observations
        if self.discrete:
            self._avail[:] = True

    # ----------------------------------------------------------------------------- read-only views
    @property
    def positions(self) -> np.ndarray:
        """``[B, E, 2]`` float64 positions (predators, prey, landmarks), a read-only view."""
        view = self.world.pos.transpose(2, 1, 0)
        view.flags.writeable = False
        return view

    @property
    def velocities(self) -> np.ndarray:
        """``[B, E, 2]`` float64 velocities (landmarks: zero), a read-only view."""
        view = self.world.vel.transpose(2, 1, 0)
        view.flags.writeable = False
        return view

    @property
    def prey_forces(self) -> np.ndarray:
        """``[B, M, 2]`` the prey forces chosen at the last step (zeros after reset), read-only."""
        view = self._prey_force.transpose(2, 1, 0)
        view.flags.writeable = False
        return view

    # ----------------------------------------------------------------------------- task hooks
    def _reset_copies(self, copies: np.ndarray, options: dict[str, Any] | None) -> None:
        N, M, L = self.n_predators, self.n_prey, self.n_landmarks
        A = N + M
        draw = self.reset_random.uniform_for(copies, self._reset_draw)  # [C, 2E]
        pos, vel = self.world.pos, self.world.vel
        C = len(copies)
        agents = draw[:, : 2 * A].reshape(C, A, 2) * (2.0 * AGENT_SPAWN) - AGENT_SPAWN
        marks = draw[:, 2 * A :].reshape(C, L, 2) * (2.0 * LANDMARK_SPAWN) - LANDMARK_SPAWN
        pos[:, :A, copies] = agents.transpose(2, 1, 0)
        pos[:, A:, copies] = marks.transpose(2, 1, 0)
        vel[:, :, copies] = 0.0
        self._prey_force[:, :, copies] = 0.0
        if options and options.get("layout") is not None:
            self._apply_layout(copies, options["layout"])
        self._pp_fresh = False

    def _apply_layout(self, copies: np.ndarray, layout: dict[str, Any]) -> None:
        if not isinstance(layout, dict):
            raise ValueError(f"continuous_pp: reset option 'layout' must be a dict, got {type(layout).__name__}")
        unknown = sorted(set(layout) - set(_LAYOUT_KEYS))
        if unknown:
            raise ValueError(f"continuous_pp: unknown layout key(s) {unknown}; allowed: {list(_LAYOUT_KEYS)}")
        N, M, L = self.n_predators, self.n_prey, self.n_landmarks
        slots = {
            "predators": (self.world.pos, 0, N),
            "prey": (self.world.pos, N, M),
            "landmarks": (self.world.pos, N + M, L),
            "predator_velocities": (self.world.vel, 0, N),
            "prey_velocities": (self.world.vel, N, M),
        }
        for key in _LAYOUT_KEYS:
            if key not in layout:
                continue
            target, start, n = slots[key]
            value = np.asarray(layout[key], dtype=np.float64)
            if value.shape == (n, 2):
                value = np.broadcast_to(value, (len(copies), n, 2))
            if value.shape != (len(copies), n, 2):
                raise ValueError(f"continuous_pp: layout[{key!r}] must have shape ({n}, 2) or ({len(copies)}, {n}, 2), got {value.shape}")
            if not np.all(np.isfinite(value)):
                raise ValueError(f"continuous_pp: layout[{key!r}] must be finite")
            target[:, start : start + n, copies] = value.transpose(2, 1, 0)

    def _update_pair_geometry(self) -> None:
        """Prey-minus-predator vectors ``[2, M, N, B]`` and distances at the current positions."""
        N, M = self.n_predators, self.n_prey
        pos, delta, dist = self.world.pos, self._pp_delta, self._pp_dist
        np.subtract(pos[:, N : N + M, None, :], pos[:, None, :N, :], out=delta)
        np.multiply(delta[0], delta[0], out=dist)
        dist += delta[1] * delta[1]
        np.sqrt(dist, out=dist)
        self._pp_fresh = True

    def _step_copies(self, actions: np.ndarray, invalid: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        N = self.n_predators
        force = self._force
        # 1. predator forces from the actions alone
        if self.discrete:
            direction = DISCRETE_DIRECTIONS[actions]  # [B, N, 2]
        else:
            # the core validated (or clipped) already; the env clips itself (docs/reference/continuous_pp.md §4)
            direction = np.clip(actions, -1.0, 1.0)
        np.multiply(direction.T, PREDATOR_ACCEL, out=force[:, :N])
        # 2. prey forces from the heuristic, on the positions at the start of the step
        if not self._pp_fresh:
            self._update_pair_geometry()
        uniforms = self.random.uniform(self.prey.uniforms_per_step)
        self.prey.forces(self._pp_delta, self._pp_dist, uniforms, self._prey_force)
        force[:, N:] = self._prey_force
        # 3. contact forces, 4. integration
        force += self.world.contact_forces()
        self.world.integrate(force)
        # 5. reward from the new positions (the geometry is reused by the next step's prey)
        self._update_pair_geometry()
        reward = catch_reward(self._pp_dist, axis=(0, 1))
        return reward, np.zeros(self.num_envs, dtype=bool), {}

    def _write_observations(self, copies: np.ndarray | None) -> None:
        # All copies are written whatever ``copies`` says: the copies of this env always end
        # together (fixed episode length), so a partial write would save nothing.
        B = self.num_envs
        for b0 in range(0, B, self._obs_chunk):
            b1 = min(B, b0 + self._obs_chunk)
            self._observe_chunk(b0, b1)
        np.copyto(self._state, self._obs.reshape(B, -1))

    def _observe_chunk(self, b0: int, b1: int) -> None:
        """Observations of copies ``b0:b1``, built feature-major then transposed into ``_obs``."""
        N, M, L = self.n_predators, self.n_prey, self.n_landmarks
        A, c = N + M, b1 - b0
        pos, vel = self.world.pos[:, :, b0:b1], self.world.vel[:, :, b0:b1]
        rel, dist, tmp, visible = self._rel[..., :c], self._rel_dist[..., :c], self._rel_tmp[..., :c], self._visible[..., :c]
        np.subtract(pos[:, None, :, :], pos[:, :N, None, :], out=rel)  # p_e - p_i
        np.multiply(rel[0], rel[0], out=dist)
        np.multiply(rel[1], rel[1], out=tmp)
        np.add(dist, tmp, out=dist)
        np.sqrt(dist, out=dist)
        np.less_equal(dist, self.agent_view_radius, out=visible)
        np.multiply(rel, visible, out=rel)
        obs = self._obs_t[..., :c]  # [N, O, c]
        obs[:, 0:2] = vel[:, :N].transpose(1, 0, 2)
        obs[:, 2:4] = pos[:, :N].transpose(1, 0, 2)
        o = 4 + 2 * L
        obs[:, 4:o:2] = rel[0, :, A:]
        obs[:, 5:o:2] = rel[1, :, A:]
        p = o + 2 * (A - 1)
        for axis in (0, 1):
            block = obs[:, o + axis : p : 2]  # [N, A - 1, c]
            np.copyto(block, rel[axis, :, 1:A])
            np.copyto(block, rel[axis, :, : A - 1], where=self._before_self)
            np.multiply(vel[axis, None, N:A], visible[:, N:A], out=obs[:, p + axis :: 2])
        _transpose_into(self._obs[b0:b1].reshape(c, -1), obs.reshape(-1, c))

    def _fallback_actions(self) -> np.ndarray:
        return np.zeros((self.num_envs, self.n_agents), dtype=np.int64)

    def render_rgb(self, env_index: int = 0) -> np.ndarray:
        """A 700 x 700 RGB frame of copy ``env_index`` (predators red, prey green, landmarks grey)."""
        from depp_envs.continuous_pp.render import draw_frame

        if not 0 <= env_index < self.num_envs:
            raise ValueError(f"continuous_pp: env_index must be in 0..{self.num_envs - 1}, got {env_index}")
        return draw_frame(
            self.positions[env_index],
            self.n_predators,
            self.n_prey,
            self.world.sizes,
            view_radius=self.agent_view_radius if self.render_view_radius else None,
        )

    def __repr__(self) -> str:
        return (
            f"ContinuousPredatorPrey(num_envs={self.num_envs}, n_predators={self.n_predators}, n_prey={self.n_prey}, "
            f"n_landmarks={self.n_landmarks}, action_mode={self.action_mode!r})"
        )
