"""Scripted policies for the battle tests (helpers, not tests)."""

from __future__ import annotations

import numpy as np


def random_available(avail: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A uniformly random available action per agent, ``[B, N]``."""
    priority = rng.random(avail.shape) * avail
    return priority.argmax(axis=-1)


def focus_fire(env, avail: np.ndarray) -> np.ndarray:
    """battle.md §9 A8: all alive agents attack the enemy nearest to their centroid."""
    sim = env.sim
    nA = sim.n_agents
    B = sim.num_envs
    x, y, alive = sim.x, sim.y, sim.alive
    a_alive = alive[:, :nA]
    count = np.maximum(a_alive.sum(axis=1), 1)
    cx = (x[:, :nA] * a_alive).sum(axis=1) / count
    cy = (y[:, :nA] * a_alive).sum(axis=1) / count
    ex, ey, e_alive = x[:, nA:], y[:, nA:], alive[:, nA:]
    d2c = np.where(e_alive, (ex - cx[:, None]) ** 2 + (ey - cy[:, None]) ** 2, np.inf)
    team = d2c.argmin(axis=1)  # (B,)
    actions = np.zeros((B, nA), dtype=np.int64)
    for b in range(B):
        for i in range(nA):
            if not a_alive[b, i]:
                continue
            mask = avail[b, i]
            if mask[6 + team[b]]:
                actions[b, i] = 6 + team[b]
                continue
            attackable = np.flatnonzero(mask[6:])
            if attackable.size:
                d = (ex[b, attackable] - x[b, i]) ** 2 + (ey[b, attackable] - y[b, i]) ** 2
                actions[b, i] = 6 + attackable[np.argmin(d)]
                continue
            dx = ex[b, team[b]] - x[b, i]
            dy = ey[b, team[b]] - y[b, i]
            horizontal = 4 if dx > 0 else 5
            vertical = 2 if dy > 0 else 3
            first, second = (horizontal, vertical) if abs(dx) >= abs(dy) else (vertical, horizontal)
            actions[b, i] = first if mask[first] else (second if mask[second] else 1)
    return actions


def run_episodes(env, policy, n_episodes: int, seed: int) -> tuple[int, int, list[float]]:
    """Run a batched env until ``n_episodes`` episodes ended in total, counting only each copy's first
    ``n_episodes / B`` episodes; returns (episodes, wins, returns)."""
    B = env.num_envs
    per_copy = n_episodes // B
    step = env.reset(seed=seed)
    done_count = np.zeros(B, dtype=np.int64)
    wins = 0
    returns: list[float] = []
    while (done_count < per_copy).any():
        step = env.step(policy(step.avail_actions))
        ended = step.terminated | step.truncated
        for b in np.flatnonzero(ended & (done_count < per_copy)):
            wins += int(step.info["battle_won"][b])
            returns.append(float(step.info["episode_return"][b]))
        done_count += ended
    return per_copy * B, wins, returns
