"""Observations, state, reward and episode of Continuous Predator-Prey (docs/reference/continuous_pp.md §6, §8-§10; tests 1, 7-9)."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium import spaces

from depp_envs.continuous_pp import ContinuousPredatorPrey, catch_reward

# --------------------------------------------------------------------------- sizes (test 1)


SIZES = [("3a", (3, 1, 2), 16, 48), ("6a", (6, 2, 4), 30, 180), ("9a", (9, 3, 6), 44, 396)]


@pytest.mark.parametrize("scenario, counts, obs_dim, state_dim", SIZES)
@pytest.mark.parametrize("action_mode", ["continuous", "discrete"])
def test_sizes_and_spaces(scenario, counts, obs_dim, state_dim, action_mode):
    env = ContinuousPredatorPrey(scenario=scenario, action_mode=action_mode, num_envs=2)
    N, M, L = counts
    assert (env.n_predators, env.n_prey, env.n_landmarks) == counts
    assert env.possible_agents == [f"predator_{i}" for i in range(N)]
    assert env.observation_space == spaces.Box(-np.inf, np.inf, (obs_dim,), np.float32)
    assert env.state_space == spaces.Box(-np.inf, np.inf, (state_dim,), np.float32)
    if action_mode == "continuous":
        assert env.action_space == spaces.Box(-1.0, 1.0, (2,), np.float32)
    else:
        assert env.action_space == spaces.Discrete(5)
    step = env.reset(seed=0)
    assert step.obs.shape == (2, N, obs_dim) and step.obs.dtype == np.float32
    assert step.state.shape == (2, state_dim) and step.state.dtype == np.float32
    assert env.positions.shape == (2, N + M + L, 2)
    assert env.episode_limit == 25


# --------------------------------------------------------------------------- masking (test 7)


def _masking_layout(prey_distance: float) -> dict:
    direction = np.array([0.6, 0.8])
    p0 = np.array([0.3, -0.2])
    return {
        "predators": [p0, p0 + [-1.0, 1.0], p0 + [0.0, -1.51]],
        "prey": [p0 + prey_distance * direction],
        "landmarks": [p0 + [1.49, 0.0], p0 + [0.0, 1.51]],
        "predator_velocities": [[0.1, 0.2], [0.0, 0.0], [0.0, 0.0]],
        "prey_velocities": [[0.05, -0.07]],
    }


def test_observation_layout_and_masking_at_1_49_and_1_51():
    env = ContinuousPredatorPrey(scenario="3a")
    obs = env.reset(seed=0, options={"layout": _masking_layout(1.49)}).obs[0]
    # predator 0: own velocity, own absolute position, landmarks (1.49 visible, 1.51 zeroed),
    # other predators (distance sqrt(2) visible, 1.51 zeroed), the prey at 1.49 and its velocity
    expected_0 = [0.1, 0.2, 0.3, -0.2, 1.49, 0.0, 0.0, 0.0, -1.0, 1.0, 0.0, 0.0, 0.894, 1.192, 0.05, -0.07]
    np.testing.assert_allclose(obs[0], expected_0, atol=1e-6)
    # predator 1 at (-0.7, 0.8): landmark 1 at (1.0, 0.51) is visible (1.12), predator 0 at
    # (1.0, -1.0) too; landmark 0 (2.68), predator 2 (2.70) and the prey (1.90) are not
    expected_1 = [0.0, 0.0, -0.7, 0.8, 0.0, 0.0, 1.0, 0.51, 1.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    np.testing.assert_allclose(obs[1], expected_1, atol=1e-6)
    # predator 2 at (0.3, -1.71) sees nothing; its own position is absolute
    np.testing.assert_allclose(obs[2], [0.0, 0.0, 0.3, -1.71] + [0.0] * 12, atol=1e-6)


def test_prey_beyond_the_view_radius_is_zeroed_with_its_velocity():
    env = ContinuousPredatorPrey(scenario="3a")
    obs = env.reset(seed=0, options={"layout": _masking_layout(1.51)}).obs[0]
    np.testing.assert_array_equal(obs[0, 12:16], 0.0)  # relative position and velocity of the prey
    np.testing.assert_allclose(obs[0, 4:6], [1.49, 0.0], atol=1e-6)


def test_view_radius_is_inclusive_and_configurable():
    layout = {"predators": [[0, 0], [0.0, -1.5], [40, 40]], "prey": [[1.5, 0.0]], "landmarks": [[-1.5, 0], [30, 30]]}
    obs = ContinuousPredatorPrey(scenario="3a").reset(seed=0, options={"layout": layout}).obs[0, 0]
    np.testing.assert_allclose(obs[4:6], [-1.5, 0.0])  # distance exactly 1.5 is visible
    np.testing.assert_allclose(obs[8:10], [0.0, -1.5])
    np.testing.assert_allclose(obs[12:14], [1.5, 0.0])
    narrow = ContinuousPredatorPrey(scenario="3a", agent_view_radius=1.0).reset(seed=0, options={"layout": layout}).obs[0, 0]
    np.testing.assert_array_equal(narrow[4:16], 0.0)


def test_other_agents_order_skips_self():
    # 6a: predator 2 lists predators 0, 1, 3, 4, 5, then prey 0, 1
    predators = [[0.1 * i, 0.0] for i in range(6)]
    prey = [[0.05, 0.3], [0.15, 0.3]]
    landmarks = [[50.0, 50.0 + i] for i in range(4)]
    layout = {"predators": predators, "prey": prey, "landmarks": landmarks, "prey_velocities": [[0.01, 0.02], [0.03, 0.04]]}
    obs = ContinuousPredatorPrey(scenario="6a").reset(seed=0, options={"layout": layout}).obs[0, 2]
    assert obs.shape == (30,)
    np.testing.assert_allclose(obs[:4], [0.0, 0.0, 0.2, 0.0], atol=1e-7)
    np.testing.assert_array_equal(obs[4:12], 0.0)  # four far landmarks
    others = [-0.2, 0, -0.1, 0, 0.1, 0, 0.2, 0, 0.3, 0, -0.15, 0.3, -0.05, 0.3]
    np.testing.assert_allclose(obs[12:26], others, atol=1e-7)
    np.testing.assert_allclose(obs[26:30], [0.01, 0.02, 0.03, 0.04], atol=1e-7)


def test_state_is_the_concatenation_of_masked_observations():
    env = ContinuousPredatorPrey(scenario="3a", num_envs=5, clip_actions=True)
    step = env.reset(seed=0, options={"layout": _masking_layout(1.49)})
    np.testing.assert_array_equal(step.state, step.obs.reshape(5, -1))
    assert step.state[0, 6] == 0.0 and step.state[0, 7] == 0.0  # landmark 1 of predator 0 stays masked
    rng = np.random.default_rng(0)
    for _ in range(30):
        step = env.step(rng.uniform(-1, 1, (5, 3, 2)).astype(np.float32))
        np.testing.assert_array_equal(step.state, step.obs.reshape(5, -1))


# --------------------------------------------------------------------------- reward (test 8)


def test_catch_reward_boundary_is_strict():
    assert catch_reward(np.array([0.1249])) == 10.0
    assert catch_reward(np.array([0.125])) == 0.0
    assert catch_reward(np.array([0.1251])) == 0.0
    np.testing.assert_array_equal(catch_reward(np.array([[0.1249, 0.05, 0.2], [0.13, 0.3, 0.0]]), axis=1), [20.0, 10.0])


def _one_step_reward(scenario, predators, prey):
    """Reward of one no-op step; entities not listed are far away. A predator exactly on a prey
    (distance 0) exerts no contact force, and the fleeing prey moves at most 0.1 * 0.1 = 0.01."""
    env = ContinuousPredatorPrey(scenario=scenario)
    N, M, L = env.n_predators, env.n_prey, env.n_landmarks
    layout = {
        "predators": [predators.get(i, (20.0 + 5 * i, 20.0)) for i in range(N)],
        "prey": [prey.get(q, (-20.0 - 5 * q, -20.0)) for q in range(M)],
        "landmarks": [(20.0 + 5 * k, -20.0) for k in range(L)],
    }
    env.reset(seed=1, options={"layout": layout})
    action = np.zeros((1, N, 2), dtype=np.float32)
    return float(env.step(action).reward[0])


def test_reward_with_zero_one_and_two_overlapping_pairs():
    assert _one_step_reward("3a", predators={0: (1.0, 0.0)}, prey={0: (0.0, 0.0)}) == 0.0
    assert _one_step_reward("3a", predators={0: (0.0, 0.0)}, prey={0: (0.0, 0.0)}) == 10.0
    assert _one_step_reward("3a", predators={0: (0.0, 0.0), 1: (0.0, 0.0)}, prey={0: (0.0, 0.0)}) == 20.0


def test_reward_sums_over_every_prey_and_predator_pair():
    # 6a: prey 0 under predators 0 and 2, prey 1 under predator 1: three pairs
    reward = _one_step_reward("6a", predators={0: (0.0, 0.0), 2: (0.0, 0.0), 1: (3.0, 3.0)}, prey={0: (0.0, 0.0), 1: (3.0, 3.0)})
    assert reward == 30.0


def test_reward_matches_the_post_step_distances():
    env = ContinuousPredatorPrey(scenario="6a", num_envs=64, clip_actions=True)
    rng = np.random.default_rng(4)
    env.reset(seed=4)
    total = 0.0
    for _ in range(24):  # stay inside one episode (no auto-reset)
        reward = env.step(rng.uniform(-1, 1, (64, 6, 2)).astype(np.float32)).reward
        pos = env.positions
        dist = np.linalg.norm(pos[:, 6:8, None, :] - pos[:, None, :6, :], axis=-1)
        np.testing.assert_array_equal(reward, 10.0 * (dist < 0.125).sum(axis=(1, 2)))
        total += reward.sum()
    assert total > 0  # some contacts happened


# --------------------------------------------------------------------------- episode (test 9)


def test_exactly_25_steps_then_truncated_never_terminated():
    env = ContinuousPredatorPrey(scenario="3a", num_envs=3, action_mode="discrete")
    env.reset(seed=0)
    for t in range(1, 26):
        step = env.step(np.zeros((3, 3), dtype=np.int64))
        assert not step.terminated.any()
        assert step.truncated.all() == (t == 25) and step.truncated.any() == (t == 25)
    assert step.info["episode_length"].tolist() == [25, 25, 25]
    assert "final_obs" in step.info and step.info["final_obs"].shape == (3, 3, 16)
    assert env.step_count.tolist() == [0, 0, 0]  # auto-reset
    for _ in range(25):
        step = env.step(np.zeros((3, 3), dtype=np.int64))
    assert step.truncated.all()


def test_episode_limit_and_max_cycles_alias():
    env = ContinuousPredatorPrey(max_cycles=7)
    assert env.episode_limit == 7
    env.reset(seed=0)
    flags = [bool(env.step(np.zeros((1, 3, 2), dtype=np.float32)).truncated[0]) for _ in range(7)]
    assert flags == [False] * 6 + [True]
    assert ContinuousPredatorPrey(episode_limit=9, max_cycles=9).episode_limit == 9
    with pytest.raises(ValueError, match="disagree"):
        ContinuousPredatorPrey(episode_limit=9, max_cycles=10)
