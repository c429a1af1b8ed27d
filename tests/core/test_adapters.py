"""The shared ecosystem adapters on the ToyTask: ParallelEnv, joint gymnasium env and gymma mode."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from gymnasium import spaces
from toy_task import ToyTask

from depp_envs.core.gym_adapter import GymmaEnv, JointActionEnv
from depp_envs.core.parallel import ParallelEnvAdapter, make_env_functions

parallel_env, raw_env, aec_env = make_env_functions(ToyTask)


def test_parallel_reset_and_cached_spaces():
    env = parallel_env(episode_limit=5)
    obs, infos = env.reset(seed=0)
    assert env.agents == ["agent_0", "agent_1"]
    assert env.observation_space("agent_0") is env.observation_space("agent_0")
    assert env.action_space("agent_1") is env.action_space("agent_1")
    with pytest.raises(KeyError):
        env.observation_space("agent_9")
    assert obs["agent_0"].dtype == np.float32
    assert infos["agent_1"]["action_mask"].dtype == np.int8
    np.testing.assert_array_equal(infos["agent_1"]["action_mask"], [1, 1, 0])
    assert infos["agent_0"] is not infos["agent_1"]
    assert env.state().shape == (2,) and env.state_space.shape == (2,)
    assert env.metadata["is_parallelizable"] is True


def test_parallel_outputs_do_not_alias_the_env_or_each_other():
    # the adapter hands out rows of fresh arrays: writing into one agent's observation or mask must not
    # reach the env's buffers, the other agent, or the next step's outputs
    env = parallel_env(episode_limit=5)
    obs, infos = env.reset(seed=0)
    obs_1 = obs["agent_1"].copy()
    state = env.state()
    obs["agent_0"][:] = 99.0
    infos["agent_0"]["action_mask"][:] = 0
    np.testing.assert_array_equal(obs["agent_1"], obs_1)
    np.testing.assert_array_equal(env.state(), state)
    assert not np.shares_memory(obs["agent_0"], env.core._obs)
    next_obs, _, _, _, next_infos = env.step({"agent_0": 0, "agent_1": 0})  # action 0 needs the mask the env still has
    assert not np.any(next_obs["agent_0"] == 99.0)
    np.testing.assert_array_equal(next_infos["agent_1"]["action_mask"], [1, 1, 0])


def test_parallel_dead_agent_leaves_agents():
    env = parallel_env(episode_limit=5, p_end=-1.0, kill_agent_at=2)
    env.reset(seed=0)
    _, _, term, trunc, _ = env.step({"agent_0": 0, "agent_1": 0})
    assert env.agents == ["agent_0", "agent_1"] and not any(term.values())
    obs, rew, term, trunc, infos = env.step({"agent_0": 1, "agent_1": 1})
    assert term == {"agent_0": False, "agent_1": True}
    assert set(obs) == {"agent_0", "agent_1"}  # keyed by the agents live at the start of the step
    assert env.agents == ["agent_0"]
    obs, rew, term, trunc, infos = env.step({"agent_0": 1, "agent_1": 2})  # a dead agent's action is ignored
    assert set(obs) == {"agent_0"}
    env.step({"agent_0": 1})
    _, _, term, trunc, _ = env.step({"agent_0": 1})
    assert trunc == {"agent_0": True} and env.agents == []
    with pytest.raises(RuntimeError, match="no live agents"):
        env.step({"agent_0": 0})


def test_parallel_missing_or_bad_action():
    env = parallel_env()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"no action given for live agent\(s\) \['agent_1'\]"):
        env.step({"agent_0": 0})
    # the same words as the batched core for the same mistake
    with pytest.raises(ValueError, match="discrete actions must be integers, got dtype float64"):
        env.step({"agent_0": 0.5, "agent_1": 0})
    with pytest.raises(ValueError, match="integer scalar"):
        env.step({"agent_0": [0, 1], "agent_1": 0})
    with pytest.raises(ValueError, match="out of range"):
        env.step({"agent_0": 7, "agent_1": 0})


def test_parallel_noop_default_counts_invalid_and_raise_mode():
    env = parallel_env(p_end=-1.0)
    env.reset(seed=0)
    _, _, _, _, infos = env.step({"agent_0": 0, "agent_1": 2})
    assert infos["agent_0"]["invalid_actions"] == 1
    strict = parallel_env(invalid_action="raise")
    strict.reset(seed=0)
    with pytest.raises(ValueError, match="unavailable"):
        strict.step({"agent_0": 0, "agent_1": 2})


def test_parallel_dict_observation_mode():
    env = parallel_env(action_mask_in_obs=True)
    obs, infos = env.reset(seed=0)
    space = env.observation_space("agent_1")
    assert isinstance(space, spaces.Dict)
    assert space.contains(obs["agent_1"])
    np.testing.assert_array_equal(obs["agent_1"]["action_mask"], [1, 1, 0])
    np.testing.assert_array_equal(infos["agent_1"]["action_mask"], [1, 1, 0])


def test_parallel_max_cycles_alias():
    env = parallel_env(max_cycles=2, p_end=-1.0)
    env.reset(seed=0)
    env.step({"agent_0": 0, "agent_1": 0})
    _, _, _, trunc, _ = env.step({"agent_0": 0, "agent_1": 0})
    assert all(trunc.values()) and env.agents == []
    env.max_cycles = 3
    assert env.core.episode_limit == 3


def test_parallel_render_modes():
    env = parallel_env(render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape == (8, 8, 3)
    quiet = parallel_env()
    quiet.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode=None"):
        assert quiet.render() is None
    quiet.close()
    quiet.close()  # idempotent


def test_adapter_refuses_batched_or_autoreset_env():
    with pytest.raises(ValueError, match="single-copy"):
        ParallelEnvAdapter(ToyTask(num_envs=2, autoreset=False))
    with pytest.raises(ValueError, match="autoreset=False"):
        ParallelEnvAdapter(ToyTask(num_envs=1))


def test_joint_env_contract():
    env = JointActionEnv(ToyTask(num_envs=1, autoreset=False, invalid_action="noop", p_end=-1.0))
    assert env.observation_space.shape == (2, 3)
    assert isinstance(env.action_space, spaces.MultiDiscrete) and list(env.action_space.nvec) == [3, 3]
    obs, info = env.reset(seed=0)
    assert obs.shape == (2, 3) and obs.dtype == np.float32
    assert info["state"].dtype == np.float32 and info["action_mask"].shape == (2, 3)
    np.testing.assert_array_equal(env.action_masks(), [1, 1, 1, 1, 1, 0])
    u = env.core.u[0]
    obs, reward, terminated, truncated, info2 = env.step(np.array([2, 1]))
    assert isinstance(reward, float) and reward == pytest.approx(3 + u)  # team reward, not a sum over agents
    assert terminated is False and truncated is False
    assert info2 is not info and info2["state"] is not info["state"]
    assert set(info2["agent_infos"]) == {"agent_0", "agent_1"}
    with pytest.raises(ValueError, match="shape"):
        env.step(np.array([1, 1, 1]))


def test_gymma_contract():
    env = GymmaEnv(ToyTask(num_envs=1, episode_limit=2, autoreset=False, invalid_action="noop", p_end=-1.0))
    assert env.n_agents == 2 and not hasattr(env, "state_size")
    assert isinstance(env.observation_space, spaces.Tuple) and env.observation_space[0].shape == (3,)
    assert [s.n for s in env.action_space] == [3, 3]
    obs, info = env.reset(seed=0)
    assert isinstance(obs, tuple) and len(obs) == 2
    obs, reward, terminated, truncated, info = env.step([0, 2])  # unavailable: executed as no-op
    assert isinstance(reward, float) and truncated is False and info["episode_limit"] is False
    assert info["invalid_actions"] == 1
    assert all(isinstance(v, (int, float, bool)) for v in info.values())
    obs, reward, terminated, truncated, info = env.step([0, 0])
    assert truncated is True and terminated is False and info["episode_limit"] is True


def test_gymma_episode_limit_false_on_termination():
    env = GymmaEnv(ToyTask(num_envs=1, episode_limit=50, autoreset=False, invalid_action="noop", p_end=2.0))
    env.reset(seed=0)
    _, _, terminated, truncated, info = env.step([0, 0])
    assert terminated is True and truncated is False and info["episode_limit"] is False


def test_no_warnings_from_joint_env_under_gym_checker():
    from gymnasium.wrappers import PassiveEnvChecker

    env = PassiveEnvChecker(JointActionEnv(ToyTask(num_envs=1, autoreset=False, invalid_action="noop")))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env.reset(seed=0)
        env.step(env.action_space.sample())


def test_unknown_configuration_key_is_a_value_error_listing_allowed_keys():
    import depp_envs

    with pytest.raises(ValueError, match=r"unknown configuration key\(s\) \['obs_colour'\]; allowed keys: .*obs_last_action"):
        depp_envs.make("depp/Battle-3m-v0", obs_colour=True)
    with pytest.raises(ValueError, match=r"unknown configuration key\(s\) \['speed'\]"):
        depp_envs.make_batched("matrix_games/Climbing-v0", 2, speed=3)
