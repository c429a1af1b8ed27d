"""Shared helpers of the Continuous Predator-Prey tests: hand-built scenes via the layout hook."""

from __future__ import annotations

import numpy as np
import pytest

from depp_envs.continuous_pp import ContinuousPredatorPrey


def _far_layout(n_predators: int, n_prey: int, n_landmarks: int) -> dict[str, np.ndarray]:
    """Every entity far from the origin and from each other (no contact force reaches anything).

    Predators on a line at y = +100, prey at y = -100, landmarks at x = -100: all pairwise
    surface gaps are at least several units, where the contact term is exactly 0.
    """
    return {
        "predators": np.array([[100.0 + 10.0 * i, 100.0] for i in range(n_predators)]),
        "prey": np.array([[100.0 + 10.0 * q, -100.0] for q in range(n_prey)]),
        "landmarks": np.array([[-100.0, 100.0 + 10.0 * k] for k in range(n_landmarks)]).reshape(n_landmarks, 2),
    }


def _scene(env: ContinuousPredatorPrey, seed: int = 0, **placed: dict) -> np.ndarray:
    """Reset ``env`` with everything far away, then the given entities placed; returns obs.

    ``placed``: layout key -> {index: (x, y)} (entities not named stay far away), or a full array
    for the velocity keys.
    """
    layout = _far_layout(env.n_predators, env.n_prey, env.n_landmarks)
    for key, rows in placed.items():
        base = layout.get(key)
        if base is None:
            layout[key] = np.asarray(rows, dtype=np.float64)
            continue
        for index, value in rows.items():
            base[index] = value
    return env.reset(seed=seed, options={"layout": layout}).obs


@pytest.fixture
def far_layout():
    """``far_layout(N, M, L)``: a layout dict with every entity far from everything else."""
    return _far_layout


@pytest.fixture
def scene():
    """``scene(env, seed=0, predators={0: (x, y)}, prey={...}, landmarks={...}, predator_velocities=array)``."""
    return _scene


@pytest.fixture
def make_env():
    """Factory of batched envs that are closed after the test."""
    built: list[ContinuousPredatorPrey] = []

    def factory(**kwargs) -> ContinuousPredatorPrey:
        env = ContinuousPredatorPrey(**kwargs)
        built.append(env)
        return env

    yield factory
    for env in built:
        env.close()
