"""Discrete PP properties under random play (docs/reference/discrete_pp.md §9, §14 test 12)."""

from __future__ import annotations

import numpy as np
from dpp_scenes import make
from hypothesis import given, settings
from hypothesis import strategies as st


def random_episode_returns(env, seed: int, catch_bias: float, episodes_per_copy: int = 1) -> np.ndarray:
    """Returns of the first ``episodes_per_copy`` finished episodes of every copy under random available actions."""
    rng = np.random.default_rng(seed)
    step = env.reset(seed=seed)
    returns: list[list[float]] = [[] for _ in range(env.num_envs)]
    while min(len(r) for r in returns) < episodes_per_copy:
        priorities = rng.random(step.avail_actions.shape) * step.avail_actions
        priorities[..., 5] += catch_bias * step.avail_actions[..., 5]
        step = env.step(priorities.argmax(axis=-1))
        for j in np.flatnonzero(step.terminated | step.truncated):
            returns[j].append(float(step.info["episode_return"][j]))
    return np.array([r[:episodes_per_copy] for r in returns])


@settings(max_examples=12, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    punishment=st.sampled_from([0.0, -1.0, -1.25, -1.5, -2.0]),
    catch_bias=st.sampled_from([0.0, 0.5, 2.0]),
)
def test_random_play_never_exceeds_40(seed, punishment, catch_bias):
    env = make(num_envs=24, miscapture_punishment=punishment)
    returns = random_episode_returns(env, seed, catch_bias)
    assert returns.max() <= 40.0
    if punishment == 0.0:
        assert returns.min() >= 0.0


@settings(max_examples=6, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_each_capture_freezes_at_least_two_so_at_most_four_captures(seed):
    env = make(num_envs=16)
    rng = np.random.default_rng(seed)
    step = env.reset(seed=seed)
    for _ in range(400):
        priorities = rng.random(step.avail_actions.shape) * step.avail_actions
        priorities[..., 5] += 2.0 * step.avail_actions[..., 5]
        step = env.step(priorities.argmax(axis=-1))
        assert np.all(step.info["prey_caught"] <= 4)
        assert np.all(step.info["frozen_agents"] >= 2 * step.info["prey_caught"])
        assert np.all(step.info["episode_return"] == 10.0 * step.info["prey_caught"])  # p = 0: only captures pay
        # one entity per cell: the state has exactly one flag per occupied cell
        assert step.state.reshape(16, 100, 3).sum(axis=2).max() <= 1.0
