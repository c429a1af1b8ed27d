"""Continuous Predator-Prey through the ecosystem APIs (docs/reference/interfaces.md §3-§7), seeding and bad input."""

from __future__ import annotations

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

import subprocess  # noqa: E402
import sys  # noqa: E402
import warnings  # noqa: E402

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import pettingzoo  # noqa: E402
import pytest  # noqa: E402
from gymnasium import spaces  # noqa: E402
from pettingzoo.test import api_test, max_cycles_test, parallel_api_test, parallel_seed_test, render_test, state_test  # noqa: E402

import depp_envs  # noqa: E402
from depp_envs import continuous_pp_v0  # noqa: E402
from depp_envs.continuous_pp import ContinuousPredatorPrey  # noqa: E402

# the plane is unbounded, so the observation and state Boxes are infinite: PettingZoo and
# Gymnasium warn about it, which is expected (docs/reference/interfaces.md §5.4)
pytestmark = pytest.mark.filterwarnings("ignore:.*infinity.*:UserWarning")

SCENARIOS = ["3a", "6a", "9a"]
IDS = [f"depp/ContinuousPP-{s}-v0" for s in SCENARIOS] + [f"depp/ContinuousPP-{s}-discrete-v0" for s in SCENARIOS]


# --------------------------------------------------------------------------- registration


def test_ids_are_registered_in_both_registries():
    for env_id in IDS:
        assert env_id in gym.registry
        assert env_id in depp_envs.registered_ids()
    env = pettingzoo.make("parallel", "depp/ContinuousPP-6a-discrete-v0")
    assert env.core.action_mode == "discrete" and env.core.n_predators == 6
    aec = pettingzoo.make("aec", "depp/ContinuousPP-9a-v0")
    assert isinstance(aec.action_space("predator_0"), spaces.Box)


def test_make_and_make_batched_pass_keys_through():
    env = depp_envs.make("depp/ContinuousPP-3a-v0", n_landmarks=0, agent_view_radius=2.0)
    assert env.observation_space("predator_0").shape == (12,)
    batched = depp_envs.make_batched("depp/ContinuousPP-9a-discrete-v0", num_envs=8, seed=3)
    assert batched.num_envs == 8 and batched.discrete
    assert batched.reset().obs.shape == (8, 9, 44)


def test_module_metadata():
    env = continuous_pp_v0.parallel_env()
    assert env.metadata["name"] == "continuous_pp_v0"
    assert env.metadata["render_modes"] == ["human", "rgb_array"]
    assert env.metadata["render_fps"] == 10
    assert env.metadata["is_parallelizable"] is True


def test_module_prefix_gym_make_in_a_fresh_interpreter():
    code = "import gymnasium as gym; e = gym.make('depp_envs:depp/ContinuousPP-3a-v0'); print(e.observation_space.shape)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.strip() == "(3, 16)"


# --------------------------------------------------------------------------- PettingZoo


@pytest.mark.parametrize("scenario", SCENARIOS)
@pytest.mark.parametrize("action_mode", ["continuous", "discrete"])
def test_parallel_api(scenario, action_mode):
    parallel_api_test(continuous_pp_v0.parallel_env(scenario=scenario, action_mode=action_mode), num_cycles=1000)


def test_parallel_api_with_mask_in_obs():
    parallel_api_test(continuous_pp_v0.parallel_env(action_mode="discrete", action_mask_in_obs=True), num_cycles=200)


@pytest.mark.parametrize("action_mode", ["continuous", "discrete"])
def test_parallel_seed(action_mode):
    parallel_seed_test(lambda: continuous_pp_v0.parallel_env(action_mode=action_mode))


@pytest.mark.parametrize("action_mode", ["continuous", "discrete"])
def test_aec_api(action_mode):
    api_test(continuous_pp_v0.env(action_mode=action_mode), num_cycles=1000)


def test_aec_env_clips_out_of_range_actions():
    env = continuous_pp_v0.env()
    env.reset(seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the wrapper warns that it clips
        env.step(np.array([5.0, -7.0], dtype=np.float32))


@pytest.mark.parametrize("action_mode", ["continuous", "discrete"])
def test_render(action_mode):
    render_test(lambda render_mode=None: continuous_pp_v0.env(render_mode=render_mode, action_mode=action_mode))


def test_max_cycles():
    max_cycles_test(continuous_pp_v0)


@pytest.mark.parametrize("action_mode", ["continuous", "discrete"])
def test_state(action_mode):
    state_test(continuous_pp_v0.env(action_mode=action_mode), continuous_pp_v0.parallel_env(action_mode=action_mode))


def test_parallel_episode_truncates_at_25_with_team_rewards_and_masks():
    env = continuous_pp_v0.parallel_env(action_mode="discrete")
    _obs, infos = env.reset(seed=0)
    assert all(info["action_mask"].dtype == np.int8 and info["action_mask"].tolist() == [1] * 5 for info in infos.values())
    steps = 0
    while env.agents:
        _obs, rewards, terms, truncs, infos = env.step({a: 2 for a in env.agents})
        steps += 1
        assert len(set(rewards.values())) == 1 and all(isinstance(r, float) for r in rewards.values())
        assert not any(terms.values())
        assert all(truncs.values()) == (steps == 25)
    assert steps == 25
    continuous = continuous_pp_v0.parallel_env()
    _obs, infos = continuous.reset(seed=0)
    assert all("action_mask" not in info for info in infos.values())


# --------------------------------------------------------------------------- Gymnasium / SB3 / gymma


@pytest.mark.parametrize("env_id", ["depp_envs:depp/ContinuousPP-3a-v0", "depp_envs:depp/ContinuousPP-3a-discrete-v0"])
def test_gymnasium_check_env_joint(env_id):
    from gymnasium.utils.env_checker import check_env

    env = gym.make(env_id)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*infinite.*")  # unbounded plane: accepted (docs/reference/interfaces.md §5.4)
        warnings.filterwarnings("ignore", message=".*Box observation space.*")
        check_env(env.unwrapped)
    if "discrete" in env_id:
        assert env.action_space == spaces.MultiDiscrete([5, 5, 5])
    else:
        assert env.action_space == spaces.Box(-1.0, 1.0, (3, 2), np.float32)
    assert env.observation_space.shape == (3, 16)


@pytest.mark.parametrize("env_id", ["depp_envs:depp/ContinuousPP-3a-v0", "depp_envs:depp/ContinuousPP-6a-discrete-v0"])
def test_sb3_check_env(env_id):
    from stable_baselines3.common.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # SB3 notes the 2-D observation and the unbounded Box
        check_env(gym.make(env_id))


def test_gym_joint_episode_and_infos():
    env = gym.make("depp_envs:depp/ContinuousPP-3a-v0")
    _obs, info = env.reset(seed=0)
    assert info["state"].shape == (48,) and info["state"].dtype == np.float32
    for t in range(1, 26):
        _obs, reward, terminated, truncated, info2 = env.step(env.action_space.sample())
        assert isinstance(reward, float) and terminated is False and truncated is (t == 25)
        assert info2 is not info
        info = info2


def test_gymma_mode_forces_discrete_actions():
    from gymnasium.utils.env_checker import check_env

    env = gym.make("depp_envs:depp/ContinuousPP-3a-v0", api="gymma")
    raw = env.unwrapped
    assert raw.n_agents == 3 and not hasattr(raw, "state_size")
    assert raw.action_space == spaces.Tuple([spaces.Discrete(5)] * 3)
    assert raw.observation_space == spaces.Tuple([spaces.Box(-np.inf, np.inf, (16,), np.float32)] * 3)
    obs, _info = env.reset(seed=1)
    assert isinstance(obs, tuple) and len(obs) == 3
    for t in range(1, 26):
        obs, reward, terminated, truncated, info = env.step([0, 1, 4])
        assert isinstance(reward, float) and terminated is False and truncated is (t == 25)
        assert info["episode_limit"] is (t == 25)
        assert all(isinstance(v, (int, float, bool)) for v in info.values())
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*infinite.*")
        check_env(gym.make("depp_envs:depp/ContinuousPP-9a-discrete-v0", api="gymma").unwrapped)


# --------------------------------------------------------------------------- seeding (test 11)


def _rollout(env, seed, steps, action_seed=0):
    rng = np.random.default_rng(action_seed)
    first = env.reset(seed=seed)
    frames = [(first.obs, first.state, env.positions.copy())]
    for _ in range(steps):
        action = rng.uniform(-1, 1, (env.num_envs, env.n_predators, 2)).astype(np.float32)
        step = env.step(action)
        frames.append((step.obs, step.state, env.positions.copy(), step.reward, step.truncated))
    return frames


def _assert_same(a, b):
    for fa, fb in zip(a, b, strict=True):
        for xa, xb in zip(fa, fb, strict=True):
            np.testing.assert_array_equal(xa, xb)


def test_equal_seeds_give_identical_trajectories():
    make = lambda: ContinuousPredatorPrey(scenario="6a", num_envs=8)  # noqa: E731
    _assert_same(_rollout(make(), 42, 60), _rollout(make(), 42, 60))  # across an auto-reset
    other = _rollout(make(), 43, 5)
    assert not np.array_equal(other[0][2], _rollout(make(), 42, 0)[0][2])


def test_reset_without_seed_continues_the_stream():
    env = ContinuousPredatorPrey(num_envs=2)
    env.reset(seed=5)
    first = env.positions.copy()
    env.reset()
    assert not np.array_equal(first, env.positions)


def _keyed_rollout(scenario, num_envs, seed, steps, keys):
    """Rollout whose copy c acts with actions drawn from the key ``keys[c]`` (not from c itself)."""
    env = ContinuousPredatorPrey(scenario=scenario, num_envs=num_envs)
    frames = [env.reset(seed=seed).obs.copy()]
    for t in range(steps):
        action = np.stack([np.random.default_rng([0, t, k]).uniform(-1, 1, (env.n_predators, 2)) for k in keys]).astype(np.float32)
        step = env.step(action)
        frames.append(np.concatenate([step.obs.reshape(num_envs, -1), env.positions.reshape(num_envs, -1), step.reward[:, None]], axis=1))
    return frames


@pytest.mark.parametrize("scenario", ["3a", "9a"])
def test_copy_j_of_a_batch_equals_a_single_env_seeded_s_plus_j(scenario):
    batched = _keyed_rollout(scenario, 4, 100, 30, keys=[0, 1, 2, 3])  # 30 steps: across an auto-reset
    for j in range(4):
        single = _keyed_rollout(scenario, 1, 100 + j, 30, keys=[j])
        for t, (a, b) in enumerate(zip(batched, single, strict=True)):
            np.testing.assert_array_equal(a[j], b[0], err_msg=f"copy {j}, step {t}")


def test_batch_independence_holds_for_large_batches():
    # 2000 copies: several prey chunks and a different random-stream block size than B = 1
    B, seed = 2000, 7
    env = ContinuousPredatorPrey(scenario="3a", num_envs=B)
    assert env.random.block != ContinuousPredatorPrey(scenario="3a", num_envs=1).random.block
    assert env.prey.chunk < B
    env.reset(seed=seed)
    watched = [0, 1337, 1999]
    singles = {j: ContinuousPredatorPrey(scenario="3a", num_envs=1) for j in watched}
    for j, single in singles.items():
        single.reset(seed=seed + j)
    for t in range(30):
        action = np.random.default_rng([1, t]).uniform(-1, 1, (B, 3, 2)).astype(np.float32)
        step = env.step(action)
        for j, single in singles.items():
            alone = single.step(action[j : j + 1])
            np.testing.assert_array_equal(step.obs[j], alone.obs[0], err_msg=f"copy {j}, step {t}")
            np.testing.assert_array_equal(env.positions[j], single.positions[0])


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"scenario": "4a"}, "scenario"),
        ({"action_mode": "hybrid"}, "action_mode"),
        ({"n_predators": 0}, "n_predators"),
        ({"n_prey": 1.5}, "n_prey"),
        ({"n_landmarks": -1}, "n_landmarks"),
        ({"n_predators": True}, "n_predators"),
        ({"prey_samples": 0}, "prey_samples"),
        ({"agent_view_radius": -1.0}, "agent_view_radius"),
        ({"agent_view_radius": "far"}, "agent_view_radius"),
        ({"score_function": "sum"}, "score_function"),
        ({"partial_obs": False}, "partial_obs"),
        ({"state_mode": "full"}, "state_mode"),
        ({"episode_limit": 0}, "episode_limit"),
        ({"num_envs": 0}, "num_envs"),
        ({"invalid_action": "skip"}, "invalid_action"),
        ({"render_mode": "ascii"}, "render_mode"),
        ({"prey_speed": 2.0}, "unknown configuration key"),
    ],
)
def test_bad_configuration_raises_value_error(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ContinuousPredatorPrey(**kwargs)


def test_unknown_key_through_every_entry_point():
    with pytest.raises(ValueError, match="unknown configuration key"):
        continuous_pp_v0.parallel_env(speed=3)
    with pytest.raises(ValueError, match="unknown configuration key"):
        depp_envs.make_batched("depp/ContinuousPP-3a-v0", 2, speed=3)
    with pytest.raises(ValueError, match="unknown configuration key"):
        gym.make("depp_envs:depp/ContinuousPP-3a-v0", speed=3)


def test_bad_actions_raise_value_error():
    env = ContinuousPredatorPrey(num_envs=2)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros((2, 3), dtype=np.float32))
    with pytest.raises(ValueError, match="outside"):
        env.step(np.full((2, 3, 2), 1.5, dtype=np.float32))
    discrete = ContinuousPredatorPrey(num_envs=2, action_mode="discrete")
    discrete.reset(seed=0)
    with pytest.raises(ValueError, match="out of range"):
        discrete.step(np.full((2, 3), 7))
    with pytest.raises(ValueError, match="integers"):
        discrete.step(np.zeros((2, 3), dtype=np.float32))


@pytest.mark.parametrize(
    "layout, match",
    [
        ({"predators": [[0.0, 0.0]]}, "shape"),
        ({"prey": [[np.nan, 0.0]]}, "finite"),
        ({"walls": [[0.0, 0.0]]}, "unknown layout key"),
        ([[0.0, 0.0]], "must be a dict"),
    ],
)
def test_bad_layout_raises_value_error(layout, match):
    with pytest.raises(ValueError, match=match):
        ContinuousPredatorPrey().reset(seed=0, options={"layout": layout})


def test_per_copy_layout():
    env = ContinuousPredatorPrey(num_envs=2)
    env.reset(seed=0, options={"layout": {"prey": [[[0.5, 0.5]], [[-0.5, -0.5]]]}})
    np.testing.assert_array_equal(env.positions[:, 3], [[0.5, 0.5], [-0.5, -0.5]])


def test_pickle_roundtrip_and_gym_make_vec():
    import pickle

    env = ContinuousPredatorPrey(scenario="6a", num_envs=3)
    env.reset(seed=2)
    clone = pickle.loads(pickle.dumps(env))
    action = np.zeros((3, 6, 2), dtype=np.float32)
    np.testing.assert_array_equal(env.step(action).obs, clone.step(action).obs)
    vec = gym.make_vec("depp_envs:depp/ContinuousPP-3a-v0", num_envs=2, vectorization_mode="sync")
    obs, _info = vec.reset(seed=0)
    assert obs.shape == (2, 3, 16)
    obs, reward, terminated, truncated, _info = vec.step(vec.action_space.sample())
    assert reward.shape == (2,)
    vec.close()
