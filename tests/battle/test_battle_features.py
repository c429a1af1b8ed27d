"""SMAC features on placed scenes: masks, observations, state, reward, termination (docs/reference/battle.md §7, §9 A2/A5/A6).

Golden vectors are written out by hand from §7.3-§7.5 (comments give the arithmetic).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from depp_envs.battle import BattleEnv, Scenario, StarCraft2Env


def scene(units, *, map_type=None, terrain="open", orders=None, **kwargs):
    sc = Scenario(units=units, terrain=terrain, map_type=map_type, orders=orders or {}, limit=kwargs.pop("limit", 1000))
    env = BattleEnv(scenario=sc, cooldown_jitter=False, spawn_jitter=0.0, **kwargs)
    env.reset(seed=0)
    return env


def refresh(env):
    env._write_observations(None)
    return env._obs[0], env._state[0], env._avail[0]


# ------------------------------------------------------------------ A2: masks and visibility
def test_attack_range_6_is_inclusive_and_sight_9_is_strict():
    env = scene(
        [
            ("marine", "ally", 10.0, 16.0),
            ("marine", "enemy", 16.0, 16.0),  # distance exactly 6.0
            ("marine", "enemy", 10.0, 22.000001),  # 6.000001
            ("marine", "enemy", 19.0, 16.0),  # exactly 9.0: invisible
            ("marine", "enemy", 10.0, 7.001),  # 8.999: visible
        ]
    )
    obs, _, avail = refresh(env)
    assert avail.tolist() == [[False, True, True, True, True, True, True, False, False, False]]
    rows = obs[0, 4 : 4 + 4 * 5].reshape(4, 5)
    assert rows[0].tolist() == pytest.approx([1, 6 / 9, 6 / 9, 0, 1])
    assert rows[1].tolist() == pytest.approx([0, 6.000001 / 9, 0, 6.000001 / 9, 1])
    assert rows[2].tolist() == [0, 0, 0, 0, 0]
    assert rows[3].tolist() == pytest.approx([0, 8.999 / 9, 0, -8.999 / 9, 1])


def test_move_mask_uses_the_cell_one_unit_ahead():
    env = scene([("marine", "ally", 10.0, 22.9), ("marine", "ally", 12.0, 23.0), ("marine", "enemy", 20.0, 10.0)], terrain="band")
    _, _, avail = refresh(env)
    assert avail[0, 2:6].tolist() == [True, True, True, True]  # north: cell (10, floor(23.9) = 23)
    assert avail[1, 2:6].tolist() == [False, True, True, True]  # north: cell (12, 24) is blocked
    env = scene([("marine", "ally", 0.5, 9.2), ("marine", "enemy", 20.0, 10.0)], terrain="band")
    _, _, avail = refresh(env)
    assert avail[0, 2:6].tolist() == [True, True, True, False]  # west: x -0.5 is outside the map; south: cell row 8 walkable


def test_dead_agent_has_zero_obs_and_only_noop():
    env = scene([("marine", "ally", 10.0, 16.0), ("marine", "ally", 11.0, 16.0), ("marine", "enemy", 14.0, 16.0)])
    env.sim.alive[0, 1] = False
    env.sim.hp[0, 1] = 0.0
    obs, _, avail = refresh(env)
    assert not obs[1].any()
    assert avail[1].tolist() == [True] + [False] * 6
    assert env._alive[0].tolist() == [True, False]
    assert obs[0, 4 + 5 : 4 + 10].tolist() == [0, 0, 0, 0, 0]  # the dead ally's row in agent 0's obs


# ------------------------------------------------------------------ golden vectors
def test_golden_vectors_3m():
    env = scene(
        [
            ("marine", "ally", 10.0, 16.0),
            ("marine", "ally", 12.0, 16.0),
            ("marine", "ally", 10.0, 20.0),
            ("marine", "enemy", 15.0, 16.0),
            ("marine", "enemy", 16.0, 16.0),
            ("marine", "enemy", 25.0, 16.0),
        ],
        map_type="marines",
        terrain="band",
    )
    assert (env.obs_dim, env.state_dim, env.max_reward) == (30, 48, 365)
    env.sim.hp[0, 1] = 30.0
    env.sim.hp[0, 3] = 9.0
    env.sim.cooldown[0, 0] = 7.5
    obs, state, avail = refresh(env)
    r41 = math.sqrt(41) / 9
    r52 = math.sqrt(52) / 9
    r20 = math.sqrt(20) / 9
    expected_0 = [1, 1, 1, 1,
                  1, 5 / 9, 5 / 9, 0, 0.2,  1, 6 / 9, 6 / 9, 0, 1,  0, 0, 0, 0, 0,
                  1, 2 / 9, 2 / 9, 0, 30 / 45,  1, 4 / 9, 0, 4 / 9, 1,
                  1]  # fmt: skip
    expected_2 = [1, 1, 1, 1,
                  0, r41, 5 / 9, -4 / 9, 0.2,  0, r52, 6 / 9, -4 / 9, 1,  0, 0, 0, 0, 0,
                  1, 4 / 9, 0, -4 / 9, 1,  1, r20, 2 / 9, -4 / 9, 30 / 45,
                  1]  # fmt: skip
    np.testing.assert_allclose(obs[0], expected_0, atol=1e-6)
    np.testing.assert_allclose(obs[2], expected_2, atol=1e-6)
    expected_state = [1, 0.5, -0.1875, 0,  30 / 45, 0, -0.125, 0,  1, 0, -0.1875, 0.125,
                      0.2, -0.03125, 0,  1, 0, 0,  1, 0.28125, 0] + [0] * 27  # fmt: skip
    np.testing.assert_allclose(state, expected_state, atol=1e-6)
    assert avail.astype(int).tolist() == [[0, 1, 1, 1, 1, 1, 1, 1, 0], [0, 1, 1, 1, 1, 1, 1, 1, 0], [0, 1, 1, 1, 1, 1, 0, 0, 0]]
    # after a step of stops, the last-action block holds the one-hots of action 1
    step = env.step(np.array([[1, 1, 1]]))
    la = step.state[0, 21:].reshape(3, 9)
    assert la.tolist() == [[0, 1, 0, 0, 0, 0, 0, 0, 0]] * 3
    assert step.state[0, 1] == 0.0  # cooldown 7.5 - 8 ticks -> max(-0.5, 0) = 0


def _scene_2s3z(**kwargs):
    return scene(
        [
            ("stalker", "ally", 10.0, 16.0),
            ("stalker", "ally", 10.0, 18.0),
            ("zealot", "ally", 30.0, 30.0),
            ("zealot", "ally", 30.0, 28.0),
            ("zealot", "ally", 30.0, 26.0),
            ("stalker", "enemy", 14.0, 16.0),
            ("stalker", "enemy", 25.0, 5.0),
            ("zealot", "enemy", 10.0, 11.0),
            ("zealot", "enemy", 28.0, 2.0),
            ("zealot", "enemy", 2.0, 28.0),
        ],
        map_type="stalkers_and_zealots",
        **kwargs,
    )


@pytest.mark.parametrize("fix_type_bits", [False, True])
def test_golden_vectors_2s3z(fix_type_bits):
    env = _scene_2s3z(fix_type_bits=fix_type_bits)
    assert (env.obs_dim, env.state_dim, env.max_reward) == (80, 120, 1020)
    sim = env.sim
    sim.hp[0, 5], sim.shield[0, 5] = 60.0, 40.0
    sim.shield[0, 1] = 20.0
    obs, state, avail = refresh(env)
    # enemy bits: Zealot 0, Stalker 1 by default (SMAC); Stalker 0, Zealot 1 with fix_type_bits
    stalker_bits, zealot_bits = ([1, 0], [0, 1]) if fix_type_bits else ([0, 1], [1, 0])
    zero = [0] * 8
    expected = (
        [1, 1, 1, 1]
        + [1, 4 / 9, 4 / 9, 0, 0.75, 0.5] + stalker_bits
        + zero
        + [1, 5 / 9, 0, -5 / 9, 1, 1] + zealot_bits
        + zero + zero
        + [1, 2 / 9, 0, 2 / 9, 1, 0.25, 1, 0]
        + zero + zero + zero
        + [1, 1, 1, 0]
    )  # fmt: skip
    np.testing.assert_allclose(obs[0], expected, atol=1e-6)
    # state: ally rows of 7 = [hp, cd, x, y, shield, 2 bits], enemy rows of 6 = [hp, x, y, shield, 2 bits]
    np.testing.assert_allclose(state[:7], [1, 0, -0.1875, 0, 1, 1, 0], atol=1e-6)
    np.testing.assert_allclose(state[7:14], [1, 0, -0.1875, 0.0625, 0.25, 1, 0], atol=1e-6)
    np.testing.assert_allclose(state[35:41], [0.75, -0.0625, 0, 0.5] + stalker_bits, atol=1e-6)
    np.testing.assert_allclose(state[47:53], [1, (10 - 16) / 32, (11 - 16) / 32, 1] + zealot_bits, atol=1e-6)
    assert avail[0].astype(int).tolist() == [0, 1, 1, 1, 1, 1, 1, 0, 1, 0, 0]


def test_2s3z_map_enemy_zealot_bits():
    env = BattleEnv("2s3z")
    step = env.reset(seed=0)
    nA = 5
    # in the state, enemy rows [hp, x, y, shield, bit0, bit1]; enemies 0-1 Stalkers, 2-4 Zealots
    rows = step.state[0, nA * 7 : nA * 7 + 5 * 6].reshape(5, 6)
    assert rows[:, 4:].tolist() == [[0, 1], [0, 1], [1, 0], [1, 0], [1, 0]]
    step = BattleEnv("2s3z", fix_type_bits=True).reset(seed=0)
    rows = step.state[0, nA * 7 : nA * 7 + 5 * 6].reshape(5, 6)
    assert rows[:, 4:].tolist() == [[1, 0], [1, 0], [0, 1], [0, 1], [0, 1]]


def test_optional_features_values():
    # obs_pathing_grid / obs_terrain_height on a band map, agent at (10.3, 21.5): cell (10, 21), m = 2
    env = scene(
        [("marine", "ally", 10.3, 21.5), ("marine", "ally", 10.3, 12.0), ("marine", "enemy", 30.0, 12.0)],
        terrain="band",
        obs_pathing_grid=True,
        obs_terrain_height=True,
        obs_timestep_number=True,
        obs_last_action=True,
        state_timestep_number=True,
    )
    obs, state, _ = refresh(env)
    # offsets (0,4) (0,-4) (4,0) (-4,0) (2,2) (-2,-2) (2,-2) (-2,2): rows 25, 17, 21, 21, 23, 19, 19, 23
    assert obs[0, 4:12].tolist() == [0, 1, 1, 1, 1, 1, 1, 1]
    assert obs[0, 12:21].tolist() == [0, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]  # level 1: 0.25 * 2
    step = env.step(np.array([[1, 3]]))
    obs = step.obs[0]
    # last block: reserved 0, then step / limit = 1 / 1000
    assert obs[0, -2] == 0.0 and obs[0, -1] == pytest.approx(1 / 1000)
    assert step.state[0, -1] == pytest.approx(1 / 1000)
    # ally 1 is 9.5 away, invisible: its row (including its last-action one-hot) is zero
    assert not obs[0, 21 + 5 : 21 + 5 + 5 + 7].any()


# ------------------------------------------------------------------ A5: reward
def test_reward_for_killing_a_full_health_marine_on_3m():
    env = scene(
        [
            ("marine", "ally", 10.0, 16.0),
            ("marine", "ally", 10.0, 10.0),
            ("marine", "ally", 10.0, 22.0),
            ("marine", "enemy", 14.0, 16.0),
            ("marine", "enemy", 30.0, 10.0),
            ("marine", "enemy", 30.0, 22.0),
        ],
        map_type="marines",
    )
    env.sim.hp[0, 3] = 1.0  # previous health stays 45 (set at reset): the kill counts the whole 45
    step = env.step(np.array([[6, 1, 1]]))
    assert step.reward[0] == pytest.approx((45 + 10) / 18.25, abs=1e-9)
    assert step.reward[0] == pytest.approx(3.0137, abs=1e-4)
    assert step.info["dead_enemies"][0] == 1 and step.info["dead_allies"][0] == 0


def test_negative_and_sparse_rewards():
    units = [("marine", "ally", 10.0, 16.0), ("marine", "enemy", 14.0, 16.0)]
    orders = {1: ("attack", 0)}
    env = scene(units, orders=orders, reward_only_positive=False)
    step = env.step(np.array([[6]]))  # both fire once (tick 0): 6 dealt, 6 taken
    assert step.reward[0] == pytest.approx((6 - 0.5 * 6) / (255 / 20))
    env = scene(units, orders=orders, reward_sparse=True)
    env.sim.hp[0, 1] = 1.0
    step = env.step(np.array([[6]]))
    assert step.terminated[0] and step.info["battle_won"][0]
    assert step.reward[0] == pytest.approx(1 / (255 / 20))
    env = scene(units, orders=orders, reward_scale=False)
    env.sim.hp[0, 1] = 1.0
    step = env.step(np.array([[6]]))
    assert step.reward[0] == pytest.approx(45 + 10 + 200)


def test_shield_regeneration_reward_abs_versus_clip():
    for mode, positive in (("abs", True), ("clip", False)):
        env = BattleEnv("2s3z", positive_reward_mode=mode, cooldown_jitter=False)
        env.reset(seed=0)
        env.sim.shield[0, 5] = 70.0  # enemy Stalker 0, never hit: regenerates 8 ticks x 0.125 = 1
        env._prev_health[0, 5] = 150.0
        step = env.step(np.ones((1, 5), dtype=np.int64))
        if positive:
            assert step.reward[0] == pytest.approx(1.0 / (1020 / 20))
        else:
            assert step.reward[0] == 0.0


# ------------------------------------------------------------------ A6: termination
def test_timeout_truncates_without_bonus_core_and_adapter():
    env = BattleEnv("3m", episode_limit=4, autoreset=False)
    env.reset(seed=0)
    for _ in range(4):
        step = env.step(np.ones((1, 3), dtype=np.int64))  # stop: enemies need ~7 steps to arrive
        assert step.reward[0] == 0.0
    assert step.truncated[0] and not step.terminated[0]
    assert step.info["episode_limit"][0] and not step.info["battle_won"][0]
    smac = StarCraft2Env(map_name="3m", episode_limit=4)
    smac.reset()
    for _ in range(4):
        reward, terminated, info = smac.step([1, 1, 1])
    assert terminated and info["episode_limit"] is True and reward == 0.0 and info["battle_won"] is False
    assert smac.get_stats()["timeouts"] == 1 and smac.get_stats()["battles_draw"] == 1
    smac = StarCraft2Env(map_name="3m", episode_limit=4, report_episode_limit=False)
    smac.reset()
    for _ in range(4):
        reward, terminated, info = smac.step([1, 1, 1])
    assert terminated and "episode_limit" not in info


def test_loss_when_all_allies_die():
    env = scene([("marine", "ally", 10.0, 16.0), ("marine", "enemy", 14.0, 16.0)], orders={1: ("attack", 0)}, autoreset=False)
    env.sim.hp[0, 0] = 1.0
    step = env.step(np.array([[1]]))
    assert step.terminated[0] and not step.info["battle_won"][0] and step.info["dead_allies"][0] == 1
    assert step.reward[0] == 0.0  # ally damage is ignored, reward_defeat = 0
