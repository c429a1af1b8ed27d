"""Discrete PP through the ecosystem: PettingZoo, Gymnasium, SB3, epymarl's gymma mode, registration."""

from __future__ import annotations

import os
import subprocess
import sys
import warnings

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

import gymnasium as gym
import numpy as np
import pettingzoo
import pytest
from dpp_scenes import CATCH, STAY
from gymnasium import spaces
from pettingzoo.test import api_test, max_cycles_test, parallel_api_test, parallel_seed_test, state_test

import depp_envs
from depp_envs import discrete_pp_v0
from depp_envs._ids import DISCRETE_PP_IDS

pytestmark = [
    pytest.mark.filterwarnings("ignore:Observation numpy array is all zeros"),  # frozen predators see nothing
    pytest.mark.filterwarnings("ignore:The old environment creation API:DeprecationWarning"),
]

IDS = {
    "depp/DiscretePP-v0": 0.0,
    "depp/DiscretePP-punish-v0": -2.0,
    "depp/DiscretePP-punish1-v0": -1.0,
    "depp/DiscretePP-punish1.25-v0": -1.25,
    "depp/DiscretePP-punish1.5-v0": -1.5,
}


# --------------------------------------------------------------------------- PettingZoo test utilities
@pytest.mark.parametrize("action_mask_in_obs", [False, True])
def test_parallel_api_test(action_mask_in_obs):
    parallel_api_test(discrete_pp_v0.parallel_env(action_mask_in_obs=action_mask_in_obs), num_cycles=1000)


@pytest.mark.parametrize("preset", ["pymarl2", "pred_prey_punish"])
def test_parallel_seed_test(preset):
    parallel_seed_test(lambda: discrete_pp_v0.parallel_env(preset=preset))


def test_aec_api_test():
    api_test(discrete_pp_v0.env(), num_cycles=1000)


def test_aec_api_test_dict_observations():
    api_test(discrete_pp_v0.env(action_mask_in_obs=True), num_cycles=300)


def test_max_cycles_test():
    max_cycles_test(discrete_pp_v0)


def test_state_test():
    state_test(discrete_pp_v0.env(), discrete_pp_v0.parallel_env())


# --------------------------------------------------------------------------- ParallelEnv specifics
def test_parallel_env_dicts_and_team_reward():
    env = discrete_pp_v0.parallel_env(preset="pred_prey_punish")
    observations, infos = env.reset(seed=3)
    assert env.agents == env.possible_agents
    assert all(o.shape == (75,) and o.dtype == np.float32 for o in observations.values())
    rng = np.random.default_rng(0)
    while env.agents:
        actions = {a: int(rng.choice(np.flatnonzero(infos[a]["action_mask"]))) for a in env.agents}
        live = list(env.agents)
        observations, rewards, terminations, truncations, infos = env.step(actions)
        assert set(rewards) == set(live)
        assert len(set(rewards.values())) == 1  # one team reward for everybody
        assert all(isinstance(r, float) for r in rewards.values())
        assert all(isinstance(f, bool) for f in [*terminations.values(), *truncations.values()])
        for a in live:
            assert infos[a]["action_mask"].dtype == np.int8
            assert isinstance(infos[a]["prey_caught"], int)
            assert isinstance(infos[a]["frozen_agents"], int)
            assert isinstance(infos[a]["miscaptures"], int)
        assert infos[live[0]] is not infos[live[-1]]
    with pytest.raises(RuntimeError):
        env.step({})


def test_frozen_predators_stay_in_agents():
    env = discrete_pp_v0.parallel_env(n_agents=3, n_stags=2)
    layout = {"predators": [[5, 4], [5, 6], [0, 0]], "stags": [[5, 5], [9, 9]]}
    env.reset(seed=0, options={"layout": layout})
    obs, rewards, terms, truncs, infos = env.step({"predator_0": CATCH, "predator_1": CATCH, "predator_2": STAY})
    assert rewards["predator_0"] == 10.0
    assert env.agents == ["predator_0", "predator_1", "predator_2"]
    assert infos["predator_0"]["action_mask"].tolist() == [0, 0, 0, 0, 1, 0]
    assert not obs["predator_0"].any()
    assert infos["predator_0"]["frozen_agents"] == 2
    # any action of a frozen predator is ignored (noop default of the adapters) and counted
    _, _, _, _, infos = env.step({"predator_0": 0, "predator_1": CATCH, "predator_2": STAY})
    assert infos["predator_2"]["invalid_actions"] == 2


def test_all_stay_truncates_after_200_steps_and_empties_agents():
    env = discrete_pp_v0.parallel_env()
    env.reset(seed=1)
    for t in range(1, 201):
        _, _, terms, truncs, _ = env.step({a: STAY for a in env.agents})
        assert all(v == (t == 200) for v in truncs.values())
        assert not any(terms.values())
    assert env.agents == []


def test_parallel_env_invalid_action_modes():
    env = discrete_pp_v0.parallel_env(invalid_action="raise")
    env.reset(seed=0, options={"layout": {"predators": [[0, c] for c in range(8)], "stags": [[9, c] for c in range(8)]}})
    with pytest.raises(ValueError, match="unavailable"):
        env.step({a: 3 for a in env.agents})  # up, off the grid
    env = discrete_pp_v0.parallel_env()
    env.reset(seed=0, options={"layout": {"predators": [[0, c] for c in range(8)], "stags": [[9, c] for c in range(8)]}})
    _, _, _, _, infos = env.step({a: 3 for a in env.agents})
    assert infos["predator_0"]["invalid_actions"] == 8
    assert env.state().reshape(10, 10, 3)[0, :8, 0].tolist() == [1.0] * 8  # everybody stayed


# --------------------------------------------------------------------------- registration
def test_registered_ids_and_presets():
    assert set(IDS) <= set(DISCRETE_PP_IDS)
    for env_id, punishment in IDS.items():
        assert env_id in gym.registry
        assert depp_envs.make(env_id).core.config.miscapture_punishment == punishment
        assert pettingzoo.make("parallel", env_id).core.config.miscapture_punishment == punishment
        assert gym.make(env_id).unwrapped.core.config.miscapture_punishment == punishment
        assert depp_envs.make_batched(env_id, 4).config.miscapture_punishment == punishment


def test_overrides_through_make():
    env = gym.make("depp_envs:depp/DiscretePP-punish-v0", miscapture_punishment=-3.0, n_stags=5)
    assert env.unwrapped.core.config.miscapture_punishment == -3.0 and env.unwrapped.core.config.n_stags == 5
    assert gym.make("depp/DiscretePP-v0", preset="dcg_punish_1_5").unwrapped.core.config.miscapture_punishment == -1.5
    assert pettingzoo.make("aec", "depp/DiscretePP-v0") is not None
    with pytest.raises(ValueError, match="unknown configuration key"):
        gym.make("depp/DiscretePP-v0", not_a_key=1)


def test_fresh_interpreter_module_prefix_form():
    code = "import gymnasium as gym; e = gym.make('depp_envs:depp/DiscretePP-v0'); print(e.reset(seed=0)[0].shape)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.strip() == "(8, 75)"


# --------------------------------------------------------------------------- Gymnasium, SB3, gymma
def test_gymnasium_check_env_on_the_joint_adapter():
    from gymnasium.utils.env_checker import check_env

    env = gym.make("depp_envs:depp/DiscretePP-v0")
    assert env.observation_space == spaces.Box(0.0, 1.0, (8, 75), np.float32)
    assert env.action_space == spaces.MultiDiscrete([6] * 8)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=True)


def test_sb3_check_env():
    from stable_baselines3.common.env_checker import check_env

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*unconventional shape.*")
        check_env(gym.make("depp_envs:depp/DiscretePP-punish-v0"))


def test_joint_adapter_team_reward_and_masks():
    env = gym.make("depp_envs:depp/DiscretePP-v0", n_agents=2, n_stags=1)
    layout = {"predators": [[5, 4], [5, 6]], "stags": [[5, 5]]}
    obs, info = env.reset(seed=0, options={"layout": layout})
    assert info["action_mask"].shape == (2, 6) and info["state"].shape == (300,)
    assert env.unwrapped.action_masks().shape == (12,)
    obs, reward, terminated, truncated, info = env.step(np.array([CATCH, CATCH]))
    assert reward == 10.0 and terminated is True and truncated is False  # not 20: never summed over agents


def test_gymma_mode():
    from gymnasium.utils.env_checker import check_env

    env = gym.make("depp_envs:depp/DiscretePP-v0", api="gymma")
    check_env(env.unwrapped, skip_render_check=True)
    core = env.unwrapped
    assert core.n_agents == 8 and not hasattr(core, "state_size")
    assert isinstance(env.observation_space, spaces.Tuple) and len(env.observation_space) == 8
    assert all(s.n == 6 for s in env.action_space)
    obs, info = env.reset(seed=0)
    assert isinstance(obs, tuple) and len(obs) == 8
    for t in range(1, 201):
        obs, reward, terminated, truncated, info = env.step([STAY] * 8)
        assert isinstance(reward, float) and isinstance(truncated, bool) and isinstance(terminated, bool)
        assert all(isinstance(v, (int, float, bool)) for v in info.values())
        assert {"prey_caught", "miscaptures", "frozen_agents", "episode_limit"} <= set(info)
        assert info["episode_limit"] is (t == 200)
        assert truncated is (t == 200) and terminated is False


def test_gymma_executes_unavailable_actions_as_stay():
    env = gym.make("depp_envs:depp/DiscretePP-v0", api="gymma")
    env.reset(seed=0, options={"layout": {"predators": [[0, c] for c in range(8)], "stags": [[9, c] for c in range(8)]}})
    _, _, _, _, info = env.step([3] * 8)
    assert info["invalid_actions"] == 8


def test_gymma_episode_limit_false_on_natural_end():
    env = gym.make("depp_envs:depp/DiscretePP-v0", api="gymma", n_agents=2, n_stags=1, episode_limit=1)
    env.reset(seed=0, options={"layout": {"predators": [[5, 4], [5, 6]], "stags": [[5, 5]]}})
    _, reward, terminated, truncated, info = env.step([CATCH, CATCH])
    assert reward == 10.0 and terminated is True and truncated is False and info["episode_limit"] is False


# --------------------------------------------------------------------------- copies of the env
def test_pickle_and_deepcopy_keep_the_env_working():
    import copy
    import pickle

    env = depp_envs.make_batched("depp/DiscretePP-v0", 3, invalid_action="noop")
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for clone in (pickle.loads(pickle.dumps(env)), copy.deepcopy(env)):
        original = copy.deepcopy(env)
        for _ in range(60):
            actions = rng.integers(0, 6, (3, 8))
            a, b = original.step(actions), clone.step(actions)
            np.testing.assert_array_equal(a.obs, b.obs)
            np.testing.assert_array_equal(a.state, b.state)
            np.testing.assert_array_equal(a.reward, b.reward)


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_gym_make_vec(mode):
    envs = gym.make_vec("depp_envs:depp/DiscretePP-v0", num_envs=2, vectorization_mode=mode)
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (2, 8, 75)
    for _ in range(3):
        obs, reward, terminated, truncated, _ = envs.step(envs.action_space.sample())
    assert reward.shape == (2,)
    envs.close()
