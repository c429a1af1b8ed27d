"""Helpers for hand-built Discrete Predator-Prey scenes (imported by the test modules of this folder)."""

from __future__ import annotations

import math
import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

import numpy as np

from depp_envs.predator_prey import DiscretePredatorPrey

RIGHT, DOWN, LEFT, UP, STAY, CATCH = range(6)

STAY_ONLY = [0, 0, 0, 0, 1, 0]


def make(num_envs: int = 1, **kwargs) -> DiscretePredatorPrey:
    """A batched env with ``invalid_action="raise"`` unless given."""
    kwargs.setdefault("invalid_action", "raise")
    return DiscretePredatorPrey(num_envs=num_envs, **kwargs)


def scene(predators, stags=(), hares=(), seed: int = 0, **kwargs):
    """Build an env sized to the scene (n_agents, n_stags, n_hare from the lists) and reset it there.

    The env is built without auto-reset (unless given), so that accessors still show the ended episode.
    """
    kwargs.setdefault("autoreset", False)
    kwargs.setdefault("n_agents", len(predators))
    kwargs.setdefault("n_stags", len(stags))
    kwargs.setdefault("n_hare", len(hares))
    num_envs = kwargs.pop("num_envs", 1)
    env = make(num_envs=num_envs, **kwargs)
    step = env.reset(seed=seed, options={"layout": {"predators": predators, "stags": list(stags), "hares": list(hares)}})
    return env, step


def act(env: DiscretePredatorPrey, *actions: int):
    """Step every copy with the same per-agent actions."""
    return env.step(np.tile(np.asarray(actions, dtype=np.int64), (env.num_envs, 1)))


def obs_index(i: int, j: int, channel: int, wx: int = 5) -> int:
    """Index of window cell (i, j), channel ``channel`` in a flattened observation (docs/reference/discrete_pp.md §7)."""
    return (i * wx + j) * 3 + channel


def state_index(row: int, col: int, channel: int, width: int = 10) -> int:
    """Index of grid cell (row, col), channel ``channel`` in the flattened state (docs/reference/discrete_pp.md §8)."""
    return (row * width + col) * 3 + channel


def nth_permutation(n: int, index: int) -> list[int]:
    """The ``index``-th permutation of ``range(n)`` in lexicographic order (factorial number system)."""
    items = list(range(n))
    out = []
    for k in range(n, 0, -1):
        f = math.factorial(k - 1)
        out.append(items.pop(index // f))
        index %= f
    return out


class RecordedDraws:
    """Records the per-step uniforms an env draws from its dynamics stream."""

    def __init__(self, env: DiscretePredatorPrey) -> None:
        self.log: list[np.ndarray] = []
        original = env.random.uniform

        def recording(k: int) -> np.ndarray:
            out = original(k)
            self.log.append(np.array(out, copy=True))
            return out

        env.random.uniform = recording  # instance attribute shadows the method


class ReferenceModel:
    """An independent, deliberately plain transcription of docs/reference/discrete_pp.md §5 for one copy.

    It consumes the same uniforms as the env, with the env's documented use of them: the
    predator order is permutation number ``floor(u * n!)`` (lexicographic) when ``n <= 8``, else the
    argsort of ``n`` uniforms, likewise for the prey; the direction draw of the k-th prey turn is
    ``floor(12 u)`` and picks ``free[draw * len(free) // 12]``; the rest test is ``u < p_rest``.
    """

    MOVES = [(0, 1), (1, 0), (0, -1), (-1, 0), (0, 0), (0, 0)]

    def __init__(self, env: DiscretePredatorPrey, copy: int = 0) -> None:
        cfg = env.config
        self.cfg = cfg
        self.H, self.W = cfg.world_shape
        self.pred = [tuple(p) for p in env.predator_positions[copy].tolist()]
        self.frozen = list(env.frozen[copy])
        self.prey = [tuple(p) for p in env.prey_positions[copy].tolist()]
        self.types = list(env.prey_types[copy])
        self.alive = list(env.prey_alive[copy])

    # ----------------------------------------------------------------- queries
    def on_grid_predators(self) -> set:
        return {p for p, f in zip(self.pred, self.frozen) if not f or not self.cfg.remove_frozen}

    def occupied(self) -> set:
        return self.on_grid_predators() | {q for q, a in zip(self.prey, self.alive) if a}

    def inside(self, r: int, c: int) -> bool:
        return 0 <= r < self.H and 0 <= c < self.W

    def neighbours(self, cell):
        r, c = cell
        return [(r + dr, c + dc) for dr, dc in self.MOVES[:4]]

    def mask(self, i: int) -> list[int]:
        if self.frozen[i]:
            return [0, 0, 0, 0, 1, 0][: 6 if self.cfg.capture_action else 5]
        r, c = self.pred[i]
        m = [int(self.inside(r + dr, c + dc)) for dr, dc in self.MOVES[:4]] + [1]
        if self.cfg.capture_action:
            live = {q for q, a in zip(self.prey, self.alive) if a}
            m.append(int(any(n in live for n in self.neighbours((r, c)))))
        return m

    def obs(self, i: int) -> np.ndarray:
        ry, rx = self.cfg.agent_obs
        wy, wx = 2 * ry + 1, 2 * rx + 1
        out = np.zeros(wy * wx * 3, dtype=np.float32)
        if self.frozen[i] and self.cfg.remove_frozen and self.cfg.capture_freezes:
            return out
        r0, c0 = self.pred[i]
        active = {p for p, f in zip(self.pred, self.frozen) if not f}
        for a in range(wy):
            for b in range(wx):
                cell = (r0 - ry + a, c0 - rx + b)
                if cell in active:
                    out[(a * wx + b) * 3 + 0] = 1
                for q, t, alive in zip(self.prey, self.types, self.alive):
                    if alive and q == cell:
                        out[(a * wx + b) * 3 + 1 + t] = 1
        return out

    def state(self) -> np.ndarray:
        out = np.zeros(self.H * self.W * 3, dtype=np.float32)
        for p in self.on_grid_predators():
            out[(p[0] * self.W + p[1]) * 3] = 1
        for q, t, alive in zip(self.prey, self.types, self.alive):
            if alive:
                out[(q[0] * self.W + q[1]) * 3 + 1 + t] = 1
        return out

    # ----------------------------------------------------------------- one step
    def _order(self, u: list[float], n: int) -> tuple[list[int], int]:
        if n <= 8:
            return nth_permutation(n, int(u[0] * math.factorial(n))), 1
        return sorted(range(n), key=lambda i: u[i]), n

    def step(self, actions: list[int], u: list[float]) -> tuple[float, bool]:
        cfg = self.cfg
        N, P = cfg.n_agents, cfg.n_stags + cfg.n_hare
        reward = cfg.reward_time
        order, used = self._order(u, N)
        for i in order:
            if self.frozen[i]:
                continue
            r, c = self.pred[i]
            dr, dc = self.MOVES[actions[i]]
            target = (min(max(r + dr, 0), self.H - 1), min(max(c + dc, 0), self.W - 1))
            if target in self.occupied():
                reward += cfg.reward_collision
            else:
                self.pred[i] = target
        prey_order, used_prey = self._order(u[used:], P)
        base = used + used_prey
        caught_now = 0
        for k, j in enumerate(prey_order):
            if not self.alive[j]:
                continue
            cell = self.prey[j]
            t = self.types[j]
            occupied = self.occupied()
            possible = [d for d, n in enumerate(self.neighbours(cell)) if self.inside(*n) and n not in occupied]
            on_grid = self.on_grid_predators()
            next_to_agent = any(n in on_grid for n in self.neighbours(cell))
            adjacent_active = [i for i in range(N) if not self.frozen[i] and self.pred[i] in self.neighbours(cell)]
            if cfg.capture_action:
                catchers = [i for i in adjacent_active if actions[i] == 5]
                need = cfg.capture_action_conditions[t]
                captured = len(catchers) >= need
                if 1 <= len(catchers) < need:
                    reward += cfg.miscapture_punishment
                freezing = catchers
            else:
                captured = len(possible) <= cfg.capture_conditions[t]
                freezing = adjacent_active
            if cfg.prevent_cannibalism:
                captured = captured and next_to_agent
            if captured:
                self.alive[j] = False
                caught_now += 1
                reward += cfg.reward_stag if t == 0 else cfg.reward_hare
                if cfg.capture_freezes:
                    for i in freezing:
                        self.frozen[i] = True
                continue
            p_rest = cfg.p_stags_rest if t == 0 else cfg.p_hare_rest
            rests = (u[base + P + k] < p_rest) if p_rest > 0 else False
            if not possible or rests:
                continue
            draw = int(u[base + k] * 12)
            d = possible[draw * len(possible) // 12]
            dr, dc = self.MOVES[d]
            self.prey[j] = (cell[0] + dr, cell[1] + dc)
        terminated = (not any(self.alive)) or all(self.frozen) or (cfg.capture_terminal and caught_now > 0)
        return reward, terminated
