"""Ecosystem and episode-level checks of the battle task (docs/reference/battle.md §8, §9 A7/A8/A11/A12)."""

from __future__ import annotations

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from battle_policies import focus_fire, random_available, run_episodes  # noqa: E402
from pettingzoo.test import api_test, max_cycles_test, parallel_api_test, parallel_seed_test, render_test, state_test  # noqa: E402

import depp_envs  # noqa: E402
from depp_envs import battle_v0  # noqa: E402
from depp_envs.battle import BattleEnv, StarCraft2Env  # noqa: E402

MAPS_13 = [
    "3m",
    "8m",
    "25m",
    "2s3z",
    "3s5z",
    "5m_vs_6m",
    "8m_vs_9m",
    "10m_vs_11m",
    "27m_vs_30m",
    "3s5z_vs_3s6z",
    "3s_vs_3z",
    "3s_vs_4z",
    "3s_vs_5z",
]


def test_all_13_ids_are_registered():
    ids = depp_envs.registered_ids()
    for m in MAPS_13:
        assert f"depp/Battle-{m}-v0" in ids
    env = depp_envs.make("depp/Battle-2s3z-v0")
    assert env.metadata["name"] == "battle_v0" and env.possible_agents[0] == "stalker_0"
    batched = depp_envs.make_batched("depp/Battle-3m-v0", num_envs=4, seed=3)
    assert batched.num_envs == 4 and batched.map_name == "3m"


# ------------------------------------------------------------------ PettingZoo
@pytest.mark.parametrize("mask_in_obs", [False, True])
def test_parallel_api(mask_in_obs):
    parallel_api_test(battle_v0.parallel_env(map_name="3m", action_mask_in_obs=mask_in_obs), num_cycles=200)


def test_parallel_api_heterogeneous_map():
    parallel_api_test(battle_v0.parallel_env(map_name="2s3z"), num_cycles=200)


def test_parallel_seed():
    parallel_seed_test(lambda: battle_v0.parallel_env(map_name="3m"))


def test_aec_api():
    api_test(battle_v0.env(map_name="3m"), num_cycles=200)


@pytest.mark.render
def test_render_test():
    render_test(lambda render_mode=None: battle_v0.env(map_name="3m", render_mode=render_mode))


def test_max_cycles_and_state_tests():
    max_cycles_test(battle_v0)
    state_test(battle_v0.env(map_name="3m"), battle_v0.parallel_env(map_name="3m"))


def test_dead_agents_leave_agents():
    env = battle_v0.parallel_env(map_name="3m")
    env.reset(seed=0)
    seen_partial = False
    while env.agents:
        live = list(env.agents)
        _, _, term, trunc, infos = env.step({a: 1 for a in live})  # all stop: the enemies kill them one by one
        assert set(term) == set(trunc) == set(infos) == set(live)
        alive = env.core._alive[0]
        if env.agents:
            assert env.agents == [a for i, a in enumerate(env.possible_agents) if alive[i]]
            assert all(term[a] for a in live if a not in env.agents)
            seen_partial |= len(env.agents) < 3
        else:
            assert all(infos[a]["battle_won"] is False for a in live)
    assert seen_partial


@pytest.mark.render
def test_rgb_render_frame():
    env = battle_v0.parallel_env(map_name="2s3z", render_mode="rgb_array")
    env.reset(seed=0)
    env.step({a: 4 for a in env.agents})
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.shape[1] == 640 and frame.std() > 0
    env.close()
    smac = StarCraft2Env(map_name="3m")
    smac.reset()
    assert smac.render(mode="rgb_array").shape == frame.shape
    smac.close()


# ------------------------------------------------------------------ Gymnasium
@pytest.mark.render
def test_gymnasium_check_env_and_gymma():
    from gymnasium.utils.env_checker import check_env

    env = gym.make("depp_envs:depp/Battle-3m-v0")
    check_env(env.unwrapped)
    obs, info = env.reset(seed=0)
    assert obs.shape == (3, 30) and info["action_mask"].shape == (3, 9)
    env = gym.make("depp/Battle-5m_vs_6m-v0", api="gymma")
    assert env.unwrapped.n_agents == 5
    assert isinstance(env.observation_space, gym.spaces.Tuple) and env.action_space[0].n == 12
    assert not hasattr(env.unwrapped, "state_size")
    obs, info = env.reset(seed=0)
    limit_seen = False
    for _ in range(200):
        obs, reward, terminated, truncated, info = env.step([1] * 5)  # stop every step
        assert isinstance(reward, float) and all(isinstance(v, (int, float, bool)) for v in info.values())
        if terminated or truncated:
            limit_seen = info["episode_limit"] == bool(truncated)
            assert {"battle_won", "dead_allies", "dead_enemies"} <= set(info)
            break
    assert limit_seen


# ------------------------------------------------------------------ SMAC adapter (§8.4)
def test_smac_adapter_pymarl_style_loop():
    env = StarCraft2Env(map_name="3m", seed=5)
    info = env.get_env_info()
    assert (info["n_agents"], info["n_actions"], info["obs_shape"], info["state_shape"]) == (3, 9, 30, 48)
    rng = np.random.default_rng(0)
    for _episode in range(3):
        obs, state = env.reset()
        terminated = False
        total = 0.0
        while not terminated:
            avail = env.get_avail_actions()
            assert all(len(a) == 9 for a in avail)
            actions = [int(rng.choice(np.flatnonzero(a))) for a in avail]
            reward, terminated, info = env.step(actions)
            total += reward
            assert len(env.get_obs()) == 3 and env.get_state().shape == (48,)
            assert env.get_obs_agent(1).shape == (30,) and len(env.get_avail_agent_actions(2)) == 9
        assert {"battle_won", "dead_allies", "dead_enemies"} <= set(info)
    stats = env.get_stats()
    assert stats["battles_game"] == 3 and 0.0 <= stats["win_rate"] <= 1.0 and stats["restarts"] == 0
    env.close()


def test_smac_adapter_invalid_actions():
    env = StarCraft2Env(map_name="3m")
    env.reset()
    env.step([8, 8, 8])  # attack an out-of-range enemy: executed as stop (noop fallback)
    strict = StarCraft2Env(map_name="3m", invalid_action="raise")
    strict.reset()
    with pytest.raises(ValueError, match="unavailable"):
        strict.step([8, 8, 8])


# ------------------------------------------------------------------ batched core
def test_invalid_actions_raise_by_default_in_the_core():
    env = BattleEnv("3m", num_envs=2)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="unavailable"):
        env.step(np.full((2, 3), 0))  # no-op is only for the dead
    with pytest.raises(ValueError, match="out of range"):
        env.step(np.full((2, 3), 9))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.ones((3, 3), dtype=np.int64))
    env = BattleEnv("3m", num_envs=2, invalid_action="noop")
    env.reset(seed=0)
    step = env.step(np.full((2, 3), 8))
    assert step.info["invalid_actions"].tolist() == [3, 3]


def _rollout(env, seed, n_steps, action_seed=7):
    rng = np.random.default_rng(action_seed)
    step = env.reset(seed=seed)
    out = [step]
    for _ in range(n_steps):
        step = env.step(random_available(step.avail_actions, rng))
        out.append(step)
    return out


def test_determinism_same_seed_same_trajectory():
    a = _rollout(BattleEnv("3m", num_envs=4), seed=11, n_steps=500)
    b = _rollout(BattleEnv("3m", num_envs=4), seed=11, n_steps=500)
    for sa, sb in zip(a, b):
        assert np.array_equal(sa.obs, sb.obs) and np.array_equal(sa.state, sb.state)
        assert np.array_equal(sa.avail_actions, sb.avail_actions) and np.array_equal(sa.reward, sb.reward)
        for key in ("battle_won", "dead_allies", "dead_enemies", "episode_limit"):
            assert np.array_equal(sa.info.get(key), sb.info.get(key))
    c = _rollout(BattleEnv("3m", num_envs=4), seed=12, n_steps=50)
    assert not all(np.array_equal(sa.obs, sc.obs) for sa, sc in zip(a[:51], c))


def test_copy_of_a_batch_equals_a_single_core_with_offset():
    B = 8
    rng = np.random.default_rng(3)
    batch = BattleEnv("2s3z", num_envs=B)
    singles = [BattleEnv("2s3z", num_envs=1, env_index_offset=b) for b in range(B)]
    step = batch.reset(seed=21)
    single_steps = [s.reset(seed=21) for s in singles]
    for _ in range(150):
        actions = random_available(step.avail_actions, rng)
        step = batch.step(actions)
        single_steps = [s.step(actions[b : b + 1]) for b, s in enumerate(singles)]
        for b, ss in enumerate(single_steps):
            np.testing.assert_allclose(step.obs[b], ss.obs[0], atol=1e-6)
            assert step.terminated[b] == ss.terminated[0] and step.info["battle_won"][b] == ss.info["battle_won"][0]


def test_battles_are_seeded_by_root_seed_and_global_index():
    # docs/reference/battle.md §8.2: battle b draws from SeedSequence(seed, spawn_key=(b + env_index_offset,)), so
    # battle 1 of root seed 5 and battle 0 of root seed 6 are different battles (with "seed + b"
    # they would be the same one)
    env = BattleEnv("3m", num_envs=3, env_index_offset=4)
    sequences = env.copy_seed_sequences(5)
    assert [(s.entropy, s.spawn_key) for s in sequences] == [(5, (4,)), (5, (5,)), (5, (6,))]
    a = BattleEnv("3m", num_envs=2).reset(seed=5).obs
    b = BattleEnv("3m", num_envs=2).reset(seed=6).obs
    assert not np.array_equal(a[1], b[0])
    with pytest.raises(ValueError, match="seed"):
        env.copy_seed_sequences(-1)


def test_autoreset_returns_fresh_obs_and_final_obs():
    env = BattleEnv("3m", num_envs=2, episode_limit=3)
    frozen = BattleEnv("3m", num_envs=2, episode_limit=3, autoreset=False)
    env.reset(seed=4)
    frozen.reset(seed=4)
    actions = np.ones((2, 3), dtype=np.int64)
    for _ in range(3):
        step = env.step(actions)
        fstep = frozen.step(actions)
    assert step.truncated.all() and step.info["episode_step"].tolist() == [0, 0]
    np.testing.assert_array_equal(step.info["final_obs"], fstep.obs)
    np.testing.assert_array_equal(step.info["final_state"], fstep.state)
    fresh = frozen.reset()  # the streams continue: the same draws the auto-reset used
    np.testing.assert_array_equal(step.obs, fresh.obs)
    assert not step.state[:, -27:].any()  # last actions are zero after a reset
    with pytest.raises(RuntimeError):
        BattleEnv("3m", autoreset=False).step(np.ones((1, 3), dtype=np.int64))


def test_stats_are_aggregated():
    env = BattleEnv("3m", num_envs=4, episode_limit=2)
    env.reset(seed=0)
    for _ in range(4):
        env.step(np.ones((4, 3), dtype=np.int64))
    stats = env.get_stats()
    assert stats["battles_game"] == 8 and stats["timeouts"] == 8 and stats["battles_won"] == 0 and stats["win_rate"] == 0.0


# ------------------------------------------------------------------ policies (A7, A8)
def _random_win_rate(map_name, n_episodes, B):
    env = BattleEnv(map_name, num_envs=B, copy_outputs=False)
    rng = np.random.default_rng(123)
    n, wins, _ = run_episodes(env, lambda avail: random_available(avail, rng), n_episodes, seed=1000)
    return wins / n


@pytest.mark.parametrize("map_name", ["3m", "8m", "5m_vs_6m", "2s3z", "3s5z"])
def test_random_policy_wins_at_most_2_percent_of_200(map_name):
    assert _random_win_rate(map_name, 200, 200) <= 0.02


def _focus_fire(map_name, n_episodes=200, B=100):
    env = BattleEnv(map_name, num_envs=B)
    n, wins, returns = run_episodes(env, lambda avail: focus_fire(env, avail), n_episodes, seed=2000)
    return wins / n, returns, env


def test_focus_fire_wins_many_8m_battles_and_won_episodes_return_20():
    # the rates themselves are reported (docs/fidelity.md), not held to a threshold; focus fire must still
    # win a good share of the equal 8m battles that a random policy never wins, and more on 3m than on 5m_vs_6m
    rate_8m, returns_8m, _ = _focus_fire("8m")
    assert rate_8m > 0.25
    won = [r for r in returns_8m if r > 19]
    assert won and all(abs(r - 20.0) <= 1e-6 for r in won)  # win bonus included: exactly 20 without regeneration
    rate_3m, returns_3m, _ = _focus_fire("3m")
    won = [r for r in returns_3m if r > 19]
    assert won and all(abs(r - 20.0) <= 1e-6 for r in won)
    rate_5v6, _, _ = _focus_fire("5m_vs_6m")
    assert rate_5v6 <= 0.15 and rate_3m > rate_5v6


def test_won_5m_vs_6m_episode_returns_exactly_20():
    env = BattleEnv("5m_vs_6m", num_envs=1, autoreset=False)
    step = env.reset(seed=0)
    env.sim.hp[0, 5:] = 1.0  # weakened enemies: previous health stays full, so the damage still sums to 6 x 45
    total = 0.0
    while not (step.terminated[0] or step.truncated[0]):
        step = env.step(focus_fire(env, step.avail_actions))
        total += step.reward[0]
    assert step.info["battle_won"][0] and total == pytest.approx(20.0, abs=1e-6)


@pytest.mark.parametrize("map_name", MAPS_13)
def test_invariants_under_the_random_policy(map_name):
    # docs/reference/battle.md §9 A10 (part-1 maps): centres on walkable cells and inside the map, HP and shields in range
    env = BattleEnv(map_name, num_envs=8, copy_outputs=False)
    sim = env.sim
    rng = np.random.default_rng(5)
    step = env.reset(seed=9)
    terrain = env.layout.terrain
    for _ in range(60):
        step = env.step(random_available(step.avail_actions, rng))
        alive = sim.alive
        assert ((sim.x >= 0) & (sim.x < 32) & (sim.y >= 0) & (sim.y < 32)).all()
        cells_ok = terrain.pathing[np.floor(sim.y).astype(int), np.floor(sim.x).astype(int)]
        assert cells_ok[alive].all()
        assert ((sim.hp >= 0) & (sim.hp <= sim.hp_max)).all() and ((sim.shield >= 0) & (sim.shield <= sim.shield_max)).all()
        assert (sim.hp[~alive] == 0).all()


@pytest.mark.slow
def test_determinism_over_2000_steps_with_autoresets():
    # docs/reference/battle.md §9 A11 at full length
    a = _rollout(BattleEnv("3m", num_envs=2), seed=31, n_steps=2000)
    b = _rollout(BattleEnv("3m", num_envs=2), seed=31, n_steps=2000)
    for sa, sb in zip(a, b):
        assert np.array_equal(sa.obs, sb.obs) and np.array_equal(sa.state, sb.state) and np.array_equal(sa.reward, sb.reward)
        assert np.array_equal(sa.avail_actions, sb.avail_actions)
