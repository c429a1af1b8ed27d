"""Engine mechanics on hand-placed scenes (docs/reference/battle.md §3-§6, §9 A3/A4).

Unless stated: cooldown jitter off, spawn jitter 0, open terrain, enemy AI off (passive dummies).
Every expected value is worked out by hand from the spec (comments show the arithmetic).
"""

from __future__ import annotations

import numpy as np
import pytest

from depp_envs.battle import BattleEnv, Scenario
from depp_envs.battle.engine.sim import ATTACK, ATTACK_MOVE, IDLE, MOVE


def scene(units, orders=None, *, enemy_ai=False, attack_point=None, terrain="open", num_envs=1, **kwargs):
    sc = Scenario(units=units, orders=orders or {}, enemy_ai=enemy_ai, attack_point=attack_point, terrain=terrain)
    env = BattleEnv(scenario=sc, num_envs=num_envs, cooldown_jitter=kwargs.pop("cooldown_jitter", False), spawn_jitter=0.0, **kwargs)
    env.reset(seed=0)
    return env


def fire_ticks(env, slot, n_ticks, keep_target_alive=None):
    """Ticks at which ``slot`` fired, running ``n_ticks`` ticks (optionally refilling a target's HP)."""
    sim = env.sim
    ticks = []
    for t in range(n_ticks):
        before = int(sim.attack_count[0, slot])
        sim.tick()
        if keep_target_alive is not None:
            sim.hp[0, keep_target_alive] = sim.hp_max[keep_target_alive]
            sim.shield[0, keep_target_alive] = sim.shield_max[keep_target_alive]
        if sim.attack_count[0, slot] > before:
            ticks.append(t)
    return ticks


# ------------------------------------------------------------------ clock and movement (A3)
def test_marine_moves_1_125_per_step_and_does_not_reach_its_target():
    env = scene([("marine", "ally", 10.5, 16.0), ("marine", "enemy", 30.0, 30.0)], terrain="band")
    env.step(np.array([[4]]))  # move east: target (12.5, 16)
    sim = env.sim
    # 8 ticks x 2.25 / 16 = 1.125
    assert sim.x[0, 0] == pytest.approx(11.625, abs=1e-9) and sim.y[0, 0] == pytest.approx(16.0, abs=1e-9)
    assert sim.order_kind[0, 0] == MOVE and sim.goal_x[0, 0] == 12.5


def test_stalker_moves_2_9531_times_half_a_second_per_step():
    env = scene([("stalker", "ally", 10.0, 16.0), ("zealot", "enemy", 30.0, 30.0)])
    env.step(np.array([[2]]))  # north
    assert env.sim.y[0, 0] - 16.0 == pytest.approx(1.47655, abs=1e-9)


def test_move_order_arrives_and_becomes_idle():
    env = scene([("marine", "ally", 10.0, 16.0), ("marine", "enemy", 30.0, 30.0)])
    env.step(np.array([[5]]))  # west, target (8, 16): 1.125 this step
    env.step(np.array([[0 + 1]]))  # stop: stays
    assert env.sim.x[0, 0] == pytest.approx(8.875)
    env.step(np.array([[5]]))  # new target (6.875, 16)
    env.step(np.array([[5]]))  # re-issued from 7.75: target (5.75, 16)
    assert env.sim.x[0, 0] == pytest.approx(6.625)
    sim = env.sim
    sim.issue_actions(np.array([[5]]), 2)  # target (4.625, 16): 2.0 away = 14.2 ticks at 0.140625
    for _ in range(15):
        sim.tick()
    assert sim.x[0, 0] == pytest.approx(4.625) and sim.order_kind[0, 0] == IDLE


def test_goal_outside_the_band_is_replaced_by_the_nearest_cell_centre():
    # docs/reference/battle.md §4.4 step 2: a move north from y = 22.9 targets (10.2, 24.9), cell (10, 24) is blocked,
    # so the goal becomes the centre (10.5, 23.5) of the nearest walkable cell (10, 23)
    env = scene([("marine", "ally", 10.2, 22.9), ("marine", "enemy", 30.0, 12.0)], terrain="band")
    assert env.avail_actions[0, 0, 2]
    env.sim.issue_actions(np.array([[2]]), 2)
    for _ in range(24):
        env.sim.tick()
    assert env.sim.order_kind[0, 0] == IDLE
    assert (env.sim.x[0, 0], env.sim.y[0, 0]) == pytest.approx((10.5, 23.5))


def test_soft_collision_pushes_overlapping_units_apart_half_each():
    # radii 0.375 + 0.375 = 0.75, distance 0.5: overlap 0.25, each moves 0.125 along the line
    env = scene([("marine", "ally", 10.0, 16.0), ("marine", "ally", 10.5, 16.0), ("marine", "enemy", 30.0, 30.0)])
    env.sim.tick()
    assert env.sim.x[0, :2] == pytest.approx([9.875, 10.625])
    env.sim.tick()  # no longer overlapping: nothing moves
    assert env.sim.x[0, :2] == pytest.approx([9.875, 10.625])


def test_collision_slides_along_walls():
    # vertical overlap 0.75 - 0.1 = 0.65 at the band's top edge: the upper unit would go to y 24.225
    # (cell row 24 blocked), keeps (x, 23.9); the lower one moves 0.325 down
    env = scene([("marine", "ally", 10.0, 23.8), ("marine", "ally", 10.0, 23.9), ("marine", "enemy", 30.0, 12.0)], terrain="band")
    env.sim.tick()
    assert env.sim.y[0, 0] == pytest.approx(23.8 - 0.325)
    assert (env.sim.x[0, 1], env.sim.y[0, 1]) == pytest.approx((10.0, 23.9))


def test_dead_units_do_not_collide_or_move():
    env = scene([("marine", "ally", 10.0, 16.0), ("marine", "ally", 10.5, 16.0), ("marine", "enemy", 30.0, 30.0)])
    env.sim.alive[0, 1] = False
    env.sim.tick()
    assert env.sim.x[0, :2] == pytest.approx([10.0, 10.5])


# ------------------------------------------------------------------ weapon timing (T5)
@pytest.mark.parametrize(
    "attacker, target, expected",
    [
        ("marine", "marauder", [0, 14, 28, 42, 56, 69, 83, 97]),
        ("zergling", "marauder", [0, 12, 23, 34, 45, 56, 67, 78, 89]),
        ("zealot", "marauder", [0, 20, 39, 58, 77, 96]),
        ("hydralisk", "marauder", [0, 14, 27, 40, 53]),
        ("marauder", "marauder", [0, 24, 48, 72, 96]),
        ("stalker", "marauder", [0, 30, 60, 90, 120, 150, 180, 210, 240, 270, 299]),
    ],
)
def test_fire_ticks_without_jitter(attacker, target, expected):
    env = scene([(attacker, "ally", 10.0, 16.0), (target, "enemy", 11.0, 16.0)], {0: ("attack", 1)})
    ticks = fire_ticks(env, 0, expected[-1] + 1, keep_target_alive=1)
    assert ticks == expected


def test_cooldown_jitter_mean_and_bounds():
    # T4: period 13.8 + U[-1, 2] -> mean interval 14.3, every interval in [12, 16]
    env = scene([("marine", "ally", 10.0, 16.0), ("marauder", "enemy", 11.0, 16.0)], {0: ("attack", 1)}, cooldown_jitter=True)
    ticks = np.array(fire_ticks(env, 0, 15000, keep_target_alive=1))[:1001]
    assert ticks.size == 1001
    intervals = np.diff(ticks)
    assert abs(intervals.mean() - 14.3) <= 0.15
    assert intervals.min() >= 12 and intervals.max() <= 16


# ------------------------------------------------------------------ duels (A4)
def test_marine_vs_zergling_both_fighting():
    env = scene([("marine", "ally", 10.0, 16.0), ("zergling", "enemy", 10.8, 16.0)], {0: ("attack", 1), 1: ("attack", 0)})
    sim = env.sim
    marine_fire, ling_fire = [], []
    for t in range(84):
        before = sim.attack_count[0].copy()
        sim.tick()
        if sim.attack_count[0, 0] > before[0]:
            marine_fire.append(t)
        if sim.attack_count[0, 1] > before[1]:
            ling_fire.append(t)
        if t == 69:
            # 35 - 6 * 6 + 69 ticks of 0.2734 / 16 regeneration (ticks 0..68) = 0.1790
            assert sim.hp[0, 1] == pytest.approx(35 - 36 + 69 * 0.2734 / 16 + 0.2734 / 16, abs=1e-9)
            assert sim.alive[0, 1]
        if t < 83:
            assert sim.alive[0, 1]
    assert not sim.alive[0, 1]  # dies at tick 83 from the 7th shot
    assert marine_fire == [0, 14, 28, 42, 56, 69, 83]
    assert ling_fire == [0, 12, 23, 34, 45, 56, 67, 78]
    assert sim.hp[0, 0] == pytest.approx(45 - 8 * 5)


def test_marine_vs_passive_zealot_shields_then_armor():
    env = scene([("marine", "ally", 10.0, 16.0), ("zealot", "enemy", 11.0, 16.0)], {0: ("attack", 1)})
    sim = env.sim
    shots = 0
    history = []
    for t in range(400):
        before = int(sim.attack_count[0, 0])
        sim.tick()
        if sim.attack_count[0, 0] > before:
            shots += 1
            history.append((shots, t, float(sim.shield[0, 1]), float(sim.hp[0, 1])))
        if not sim.alive[0, 1]:
            break
    assert history[7][2:] == (2.0, 100.0)  # 8 shots x 6 = 48 into shields
    assert history[8][2:] == (0.0, 97.0)  # 9th: 2 into shields, 4 - 1 = 3 into HP
    assert history[9][2:] == (0.0, 92.0)  # then 6 - 1 = 5 per shot
    assert shots == 29 and history[-1][1] == 387  # 3 + 5 * 20 >= 100 on the 29th shot, at tick 387


def test_zealot_vs_passive_stalker_double_hits_pay_armor_twice():
    env = scene([("zealot", "ally", 10.0, 16.0), ("stalker", "enemy", 11.1, 16.0)], {0: ("attack", 1)})
    sim = env.sim
    attacks = []
    for t in range(200):
        before = int(sim.attack_count[0, 0])
        sim.tick()
        if sim.attack_count[0, 0] > before:
            attacks.append((t, float(sim.shield[0, 1]), float(sim.hp[0, 1])))
        if not sim.alive[0, 1]:
            break
    assert attacks[4][1:] == (0.0, 80.0)  # 5 attacks = 10 hits of 8 = exactly 80 shields
    assert attacks[5][1:] == (0.0, 66.0)  # then each hit deals 8 - 1 = 7: 14 per attack
    assert len(attacks) == 11 and attacks[-1][0] == 192 and not sim.alive[0, 1]  # 22nd hit


def test_marine_vs_marine_mutual_kill_is_a_draw():
    env = scene([("marine", "ally", 10.0, 16.0), ("marine", "enemy", 14.0, 16.0)], {0: ("attack", 1), 1: ("attack", 0)}, autoreset=False)
    total = 0.0
    for _ in range(13):
        step = env.step(np.array([[6]]))
        total += step.reward[0]
        if step.terminated[0]:
            break
    sim = env.sim
    assert not sim.alive[0].any() and sim.tick_count[0] == 13 * 8  # tick 97 lies in the 13th step
    ticked = scene([("marine", "ally", 10.0, 16.0), ("marine", "enemy", 14.0, 16.0)], {0: ("attack", 1), 1: ("attack", 0)})
    for t in range(98):
        ticked.sim.tick()
        assert ticked.sim.alive[0].all() == (t < 97)  # both die at tick 97 (8th shots: 8 x 6 >= 45)
    assert not ticked.sim.alive[0].any() and (ticked.sim.attack_count[0] == 8).all()
    assert step.terminated[0] and not step.truncated[0] and not step.info["battle_won"][0]
    # damage 45 + kill 10, no win bonus, scaled by max_reward / 20 = (10 + 200 + 45) / 20
    assert total == pytest.approx((45 + 10) / (255 / 20))


def test_shield_regeneration_after_the_delay():
    env = scene([("marine", "ally", 10.0, 16.0), ("stalker", "enemy", 11.0, 16.0)], {0: ("attack", 1)})
    sim = env.sim
    sim.tick()  # tick 0: one shot of 6
    assert sim.shield[0, 1] == 74.0
    sim.issue_actions(np.array([[1]]), 2)  # stop
    for t in range(1, 208):
        sim.tick()
        if t == 159:
            assert sim.shield[0, 1] == 74.0
        if t == 160:
            assert sim.shield[0, 1] == 74.125
        if t == 170:
            assert sim.shield[0, 1] == pytest.approx(74 + 11 * 0.125)
    assert sim.shield[0, 1] == 80.0  # ticks 160..207: 48 x 0.125 = 6


def test_hits_of_one_tick_resolve_in_attacker_slot_order():
    # D6: a Stalker with shield 6 hit at tick 0 by a Marine (slot 0) then a Zealot (slot 1):
    # the Marine's 6 is absorbed exactly; the Zealot's two hits pay armor twice: 7 + 7 = 14.
    # (The other order would give 8 - 6 - 1 = 1 plus 7 plus 5 = 13.)
    env = scene(
        [("marine", "ally", 10.0, 16.0), ("zealot", "ally", 12.0, 17.0), ("stalker", "enemy", 12.0, 16.0)],
        {0: ("attack", 2), 1: ("attack", 2)},
    )
    env.sim.shield[0, 2] = 6.0
    env.sim.tick()
    assert env.sim.shield[0, 2] == 0.0 and env.sim.hp[0, 2] == 80.0 - 14.0
    # apply_hits directly, reversed order: Zealot hits first
    env.reset(seed=0)
    env.sim.shield[0, 2] = 6.0
    env.sim.apply_hits(np.array([0, 0, 0]), np.array([2, 2, 2]), np.array([8.0, 8.0, 6.0]))
    assert env.sim.hp[0, 2] == 80.0 - 13.0


def test_armor_minimum_damage_is_half_a_point():
    env = scene([("marine", "ally", 10.0, 16.0), ("marauder", "enemy", 12.0, 16.0)])
    env.sim.apply_hits(np.array([0]), np.array([1]), np.array([1.0]))  # 1 - armor 1 -> at least 0.5
    assert env.sim.hp[0, 1] == 124.5


def test_bonus_damage_vs_armored():
    # Stalker 13 (+5 Armored) on a Marauder (armor 1): 18 - 1 = 17; Marauder 10 (+10 Armored) on a Stalker: 20 into shields
    env = scene([("stalker", "ally", 10.0, 16.0), ("marauder", "enemy", 12.0, 16.0)], {0: ("attack", 1), 1: ("attack", 0)})
    env.sim.tick()
    assert env.sim.hp[0, 1] == 125 - 17
    assert env.sim.shield[0, 0] == 80 - 20


def test_attack_order_out_of_reach_approaches_then_fires():
    # Zealot reach 0.1 + 0.5 + 0.375 = 0.975; at distance 3 it walks 0.140625 per tick
    env = scene([("zealot", "ally", 10.0, 16.0), ("marine", "enemy", 13.0, 16.0)], {0: ("attack", 1)})
    sim = env.sim
    sim.tick()
    assert sim.x[0, 0] == pytest.approx(10.140625) and sim.attack_count[0, 0] == 0
    for _ in range(14):  # 3 - 15 * 0.140625 = 0.890625 <= 0.975 after the 15th tick's move
        sim.tick()
    assert sim.attack_count[0, 0] == 1


# ------------------------------------------------------------------ enemy AI (§5)
def test_enemy_acquires_the_nearest_ally_in_acquire_range():
    # enemy Marine scan range 5.5 + 0.375 + 0.375 = 6.25: ally 1 at 6.1 (in), ally 0 at sqrt(6.2^2 + 1) = 6.28 (out)
    env = scene([("marine", "ally", 13.8, 17.0), ("marine", "ally", 13.9, 16.0), ("marine", "enemy", 20.0, 16.0)], enemy_ai=True)
    sim = env.sim
    sim.tick()
    assert sim.order_kind[0, 2] == ATTACK and sim.order_target[0, 2] == 1
    # acquired beyond its weapon reach 5.75, it walks in at 0.140625 a tick: 5.96, 5.82, then 5.68 and fires
    assert sim.x[0, 2] == pytest.approx(20.0 - 2.25 / 16) and sim.hp[0, 1] == 45.0
    sim.tick()
    assert sim.hp[0, 1] == 45.0
    sim.tick()
    assert sim.hp[0, 1] == 39.0 and sim.hp[0, 0] == 45.0


def test_enemy_attack_moves_to_its_point_then_stands():
    env = scene([("marine", "ally", 2.0, 2.0), ("marine", "enemy", 20.0, 16.0)], enemy_ai=True, attack_point=(19.0, 16.0))
    sim = env.sim
    assert sim.order_kind[0, 1] == ATTACK_MOVE
    for _ in range(8):  # 1 unit at 0.140625 per tick: arrives on the 8th tick
        sim.tick()
    assert sim.x[0, 1] == pytest.approx(19.0)
    sim.tick()
    assert sim.x[0, 1] == pytest.approx(19.0) and sim.order_kind[0, 1] == ATTACK_MOVE


def test_enemy_retaliates_beyond_acquire_range_and_drops_when_left_alone():
    # Stalker reach 6 + 0.625 + 0.5 = 7.125 hits a Zealot at 7 > the Zealot's acquire 5 + 0.5 + 0.625 = 6.125
    env = scene([("stalker", "ally", 10.0, 16.0), ("zealot", "enemy", 17.0, 16.0)], {0: ("attack", 1)}, enemy_ai=True)
    sim = env.sim
    sim.tick()
    assert sim.shield[0, 1] == 50 - 13
    assert sim.order_kind[0, 1] == ATTACK and sim.order_target[0, 1] == 0  # retaliation
    assert sim.x[0, 1] == pytest.approx(17.0 - 2.25 / 16)
    sim.issue_actions(np.array([[1]]), 2)  # the Stalker stops attacking
    sim.tick()  # 6.86 > reach 0.1 + 1.125 and > acquire 6.125: the Zealot drops the target and stands
    x = sim.x[0, 1]
    assert sim.order_kind[0, 1] == IDLE and x == pytest.approx(17.0 - 2.25 / 16)


def test_enemy_keeps_its_target_while_in_reach():
    # two allies; the enemy acquired ally 0; ally 1 then comes closer but the enemy keeps ally 0 (E4)
    env = scene([("marine", "ally", 15.0, 16.0), ("marine", "ally", 14.0, 22.0), ("marine", "enemy", 20.0, 16.0)], enemy_ai=True)
    sim = env.sim
    sim.tick()
    assert sim.order_target[0, 2] == 0
    sim.x[0, 1], sim.y[0, 1] = 18.0, 16.5
    sim.tick()
    assert sim.order_target[0, 2] == 0


def test_goal_beyond_the_map_edge_is_clamped_not_recentred():
    # §4.4 step 1: a move east from x = 31.2 targets 33.2, clamped to 32 - 1e-6 (cell 31 is walkable on
    # the open map, so step 2 keeps it); the unit walks to the edge without leaving the map
    env = scene([("marine", "ally", 31.2, 16.3), ("marine", "enemy", 2.0, 2.0)])
    env.sim.issue_actions(np.array([[4]]), 2)
    for _ in range(12):
        env.sim.tick()
    assert env.sim.x[0, 0] == pytest.approx(32 - 1e-6) and env.sim.y[0, 0] == pytest.approx(16.3)
    assert env.sim.order_kind[0, 0] == IDLE
