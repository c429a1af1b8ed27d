"""Special weapons on hand-placed scenes (docs/reference/battle.md §3.3, §9 A4): Baneling splash and
death bursts, Colossus line splash. Cooldown and spawn jitter off, open terrain, enemy AI off.
Every expected value is worked out by hand from the spec (comments show the arithmetic).
"""

from __future__ import annotations

import numpy as np
import pytest

from depp_envs.battle import BattleEnv, Scenario

ZERG_REGEN = 0.2734 / 16  # HP per tick


def scene(units, orders=None, **kwargs):
    sc = Scenario(units=units, orders=orders or {}, terrain="open", termination=False, limit=10_000)
    env = BattleEnv(scenario=sc, num_envs=1, cooldown_jitter=False, spawn_jitter=0.0, **kwargs)
    env.reset(seed=0)
    return env


def test_baneling_splash_light_and_non_light_in_and_out_of_the_radius():
    # §9 A4: enemy Baneling at (16, 16) attacks the ally Marine at (16.9, 16) (reach 0.25 + 0.375 * 2 = 1.0 >= 0.9)
    units = [
        ("marine", "ally", 16.9, 16.0),  # 0: Light, dist 0.9: 45 - 35 = 10
        ("marauder", "ally", 16.0, 17.5),  # 1: dist 1.5 <= 2.2 + 0.5625: 16 - 1 armor = 15 -> 110
        ("zealot", "ally", 14.5, 16.0),  # 2: Light, dist 1.5 <= 2.7: 35 into 50 shields -> 15, HP 100
        ("marine", "ally", 16.0, 13.4),  # 3: dist 2.6 > 2.2 + 0.375 = 2.575: untouched
        ("baneling", "enemy", 16.0, 16.0),  # 4
        ("zergling", "enemy", 15.4, 15.4),  # 5: same side as the Baneling: no friendly fire
    ]
    env = scene(units, {4: ("attack", 0)})
    sim = env.sim
    sim.tick()
    assert sim.hp[0, 0] == pytest.approx(10.0)
    assert sim.hp[0, 1] == pytest.approx(110.0)
    assert sim.shield[0, 2] == pytest.approx(15.0) and sim.hp[0, 2] == pytest.approx(100.0)
    assert sim.hp[0, 3] == pytest.approx(45.0)
    assert sim.hp[0, 5] == pytest.approx(35.0)
    assert not sim.alive[0, 4] and sim.alive[0, :4].all()
    assert not sim.pending_burst.any()  # an exploding Baneling does not burst a second time


def test_killed_baneling_bursts_at_the_next_tick():
    # a Baneling at 1 HP shot by a Marine at tick 0 dies; its burst hits the Marine (dist 2.0 <= 2.575)
    # at tick 1 for 35 (Light): 45 -> 10; a Zealot at dist 3.0 > 2.2 + 0.5 is untouched
    units = [("marine", "ally", 14.0, 16.0), ("zealot", "ally", 19.0, 16.0), ("baneling", "enemy", 16.0, 16.0)]
    env = scene(units, {0: ("attack", 2)})
    sim = env.sim
    sim.hp[0, 2] = 1.0
    sim.tick()
    assert not sim.alive[0, 2] and sim.pending_burst[0, 2] and sim.hp[0, 0] == 45.0
    sim.tick()
    assert sim.hp[0, 0] == pytest.approx(10.0) and not sim.pending_burst.any()
    assert sim.shield[0, 1] == 50.0 and sim.hp[0, 1] == 100.0


def test_baneling_explosion_counts_as_an_enemy_death_in_the_reward():
    # the enemy Baneling explodes on the ally Marine at tick 0: delta_enemy = 30 (its HP) + 10 kill bonus;
    # reward scaled by max_reward / 20 with max_reward = 1 * 10 + 200 + 30 = 240: 40 / 12 = 3.3333
    units = [("marine", "ally", 16.9, 16.0), ("baneling", "enemy", 16.0, 16.0)]
    env = scene(units, {1: ("attack", 0)})
    step = env.step(np.array([[1]]))
    assert step.reward[0] == pytest.approx(40.0 / 12.0, abs=1e-5)


def test_colossus_line_splash():
    # §9 A4: Colossus at (10, 16) attacks the Zergling at (16, 16) (dist 6 <= 7 + 1 + 0.375);
    # along-line u = (1, 0): (16, 17.6) dv 1.6 -> (1.6 - 1.4) = 0.2 <= 0.375 hit; (16, 14.5) dv 1.5 -> 0.1 hit;
    # (16.8, 16) du 0.8 -> 0.65 > 0.375 missed; (16, 18.4) dv 2.4 -> 1.0 missed
    units = [("colossus", "ally", 10.0, 16.0)] + [
        ("zergling", "enemy", x, y) for x, y in ((16.0, 16.0), (16.0, 17.6), (16.0, 14.5), (16.8, 16.0), (16.0, 18.4))
    ]
    env = scene(units, {0: ("attack", 1)})
    sim = env.sim
    sim.tick()
    # two hits of 10 + 5 (Light), zero armor: 35 - 30 = 5, then one tick of regeneration
    hp = sim.hp[0, 1:]
    assert hp[:3] == pytest.approx([5.0 + ZERG_REGEN] * 3)
    assert hp[3:] == pytest.approx([35.0, 35.0])


def test_colossus_kills_a_passive_zergling_at_tick_24():
    # §9 A4: volley at tick 0 leaves 5 (+ regen), the volley at tick 24 kills
    env = scene([("colossus", "ally", 10.0, 16.0), ("zergling", "enemy", 14.0, 16.0)], {0: ("attack", 1)})
    sim = env.sim
    for t in range(25):
        sim.tick()
        if t < 24:
            assert sim.alive[0, 1]
    assert not sim.alive[0, 1]


# ------------------------------------------------------------------ Medivac (§3.3, §7.3, §7.8, §5 E10)
def test_medivac_heal_rate_and_energy():
    # §9 A4: 25 missing HP at 9/16 per tick: ticks 0-43 heal 44 * 0.5625 = 24.75, tick 44 the last 0.25;
    # energy 50 - 25 / 3 + 45 ticks * 0.5625 / 16 = 50 - 8.3333 + 1.5820 = 43.249
    units = [("marine", "ally", 16.0, 16.0), ("medivac", "ally", 18.0, 16.0), ("marine", "enemy", 30.0, 30.0)]
    env = scene(units, {1: ("heal", 0)})
    sim = env.sim
    sim.hp[0, 0] = 20.0
    for t in range(45):
        sim.tick()
        if t == 43:
            assert sim.hp[0, 0] == pytest.approx(44.75)
    assert sim.hp[0, 0] == pytest.approx(45.0)
    assert sim.energy[0, 1] == pytest.approx(43.249, abs=1e-3)
    e = sim.energy[0, 1]
    sim.tick()  # a full-HP target is held: no energy spent, only regeneration
    assert sim.energy[0, 1] == pytest.approx(e + 0.5625 / 16)


def test_medivac_mask_lists_allies_and_the_enemy_rows_copy_it():
    # §7.3 / §7.4 on MMM: the Medivac (ally 9) may "attack" ally j (never a Medivac), full HP included;
    # the first feature of a *visible* enemy j's row is that heal bit; invisible enemies' rows stay zero
    env = BattleEnv("MMM", num_envs=1, spawn_jitter=0.0)
    env.reset(seed=0)
    sim = env.sim
    sim.x[0, 10:] -= 8.0  # the enemy army moves next to the allies: all within sight 9 of the Medivac
    sim.x[0, 10] = 30.0  # except enemy 0 (a Marauder), far away
    env._write_observations(None)
    av, obs = env._avail[0, 9], env._obs[0, 9]
    d = np.hypot(sim.x[0, :9] - sim.x[0, 9], sim.y[0, :9] - sim.y[0, 9])
    assert (av[6:15] == (d <= 6.0)).all() and av[15] == 0  # slot 6 + 9 is the Medivac itself
    assert av[6] == 1  # ally 0 is healable ...
    de = np.hypot(sim.x[0, 10:] - sim.x[0, 9], sim.y[0, 10:] - sim.y[0, 9])
    assert de[0] >= 9.0 and (de[1:] < 9.0).all()
    row = 4 + 3 + 1  # enemy row on MMM: 4 + 3 type bits + HP (Terran: no shield)
    rows = obs[4 : 4 + 10 * row].reshape(10, row)
    assert not rows[0].any()  # ... but enemy 0 is out of sight: zero row, as in SMAC
    assert (rows[1:, 0] == av[7:16]).all() and av[7:15].any()


def test_mmm_termination_rules():
    # §9 A6: only the ally Medivac alive -> loss; only the enemy Medivac (and an ally non-Medivac) -> win
    env = BattleEnv("MMM", num_envs=2, autoreset=False, invalid_action="noop")
    env.reset(seed=0)
    sim = env.sim
    sim.alive[0, :9] = False  # env 0: ally Medivac (slot 9) alone
    sim.hp[0, :9] = 0.0
    sim.alive[1, 10:19] = False  # env 1: enemy Marauders (slots 10-11) and Marines (12-18) dead
    sim.hp[1, 10:19] = 0.0
    step = env.step(np.where(step_alive(env), 1, 0))
    assert step.terminated[0] and not step.info["battle_won"][0]
    assert step.terminated[1] and step.info["battle_won"][1]


def step_alive(env):
    return env.sim.alive[:, : env.n_agents]


def test_enemy_medivac_heals_its_most_damaged_biological_unit():
    # E10: two damaged enemy Marines in range: 20/45 (0.44) is chosen over 30/45 (0.67)
    units = [
        ("marine", "ally", 2.0, 2.0),
        ("medivac", "enemy", 16.0, 16.0),
        ("marine", "enemy", 17.0, 16.0),
        ("marine", "enemy", 15.0, 16.0),
    ]
    sc = Scenario(units=units, enemy_ai=True, termination=False, limit=10_000)
    env = BattleEnv(scenario=sc, num_envs=1, cooldown_jitter=False, spawn_jitter=0.0)
    env.reset(seed=0)
    sim = env.sim
    sim.hp[0, 2], sim.hp[0, 3] = 30.0, 20.0
    sim.tick()
    assert sim.order_target[0, 1] == 3
    assert sim.hp[0, 3] == pytest.approx(20.5625) and sim.hp[0, 2] == 30.0
