"""MMM / MMM2 features (docs/reference/battle.md §7.3-§7.6, §9 A2): a hand-placed MMM2 scene whose
observation, state and mask vectors are written out by hand from the spec's feature layout, and
the MMM unit-type bits with and without ``fix_type_bits``.

MMM2 slots (§7.1): allies 0-1 Marauders, 2-8 Marines, 9 Medivac; enemies 0-2 Marauders, 3-10
Marines, 11 Medivac. Type bits (§7.6, MMM): Marauder [1, 0, 0], Marine [0, 1, 0], Medivac [0, 0, 1]
on both sides. Row widths: enemy row 4 + 3 bits + HP = 8 (Terran: no shield), ally row 8, own block
HP + 3 bits = 4; state ally row [HP, cooldown, x, y, 3 bits] = 7, enemy row [HP, x, y, 3 bits] = 6.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from depp_envs.battle import BattleEnv

MARAUDER, MARINE, MEDIVAC = [1, 0, 0], [0, 1, 0], [0, 0, 1]
Z8 = [0.0] * 8


def _mmm2_scene():
    """MMM2 at reset, then every unit moved, damaged or killed by hand (band terrain: rows 8-23 walkable).

    Alive: ally 0 Marauder (10, 18) HP 100/125 cooldown 12; ally 2 Marine (12, 18) HP 36/45;
    ally 9 Medivac (10, 23.2) HP 150, energy 60; enemy 0 Marauder (14, 18) HP 62.5; enemy 3 Marine
    (10, 11.5) full HP; enemy 11 Medivac (13, 14) HP 75/150. Every other unit is dead.
    """
    env = BattleEnv("MMM2", num_envs=1, spawn_jitter=0.0, cooldown_jitter=False)
    env.reset(seed=0)
    sim = env.sim
    alive = {0: (10.0, 18.0, 100.0), 2: (12.0, 18.0, 36.0), 9: (10.0, 23.2, 150.0),
             10: (14.0, 18.0, 62.5), 13: (10.0, 11.5, 45.0), 21: (13.0, 14.0, 75.0)}  # fmt: skip
    for slot in range(sim.n_units):
        if slot in alive:
            sim.x[0, slot], sim.y[0, slot], sim.hp[0, slot] = alive[slot]
        else:
            sim.alive[0, slot] = False
            sim.hp[0, slot] = 0.0
    sim.cooldown[0, 0] = 12.0
    sim.energy[0, 9] = 60.0
    env._write_observations(None)
    return env


def test_mmm2_golden_observations():
    env = _mmm2_scene()
    assert (env.obs_dim, env.state_dim, env.n_actions) == (176, 322, 18)
    obs = env._obs[0]
    # ---- agent 0, Marauder at (10, 18); move cells (10, 19), (10, 17), (11, 18), (9, 18) all in the band
    # enemy 0 at (4, 0): dist 4 <= 6 attackable; enemy 3 at (0, -6.5): visible (< 9), not attackable;
    # enemy 11 (Medivac) at (3, -4): dist 5, attackable in the mask although a Marauder cannot hit air (§7.3)
    expected_0 = (
        [1, 1, 1, 1]
        + [1, 4 / 9, 4 / 9, 0, 0.5] + MARAUDER
        + Z8 + Z8
        + [0, 6.5 / 9, 0, -6.5 / 9, 1] + MARINE
        + Z8 * 7
        + [1, 5 / 9, 3 / 9, -4 / 9, 0.5] + MEDIVAC
        # ally rows 1..9: ally 2 at (2, 0), ally 9 at (0, 5.2)
        + Z8
        + [1, 2 / 9, 2 / 9, 0, 0.8] + MARINE
        + Z8 * 6
        + [1, 5.2 / 9, 0, 5.2 / 9, 1] + MEDIVAC
        + [0.8] + MARAUDER
    )  # fmt: skip
    assert len(expected_0) == 176
    np.testing.assert_allclose(obs[0], expected_0, atol=1e-6)
    # ---- agent 9, Medivac at (10, 23.2): north reads cell (10, 24), outside the band -> 0 (air units
    # included, §7.3). Heal bits: ally 0 (dist 5.2) and ally 2 (dist sqrt(4 + 27.04) = 5.5714) are
    # healable. Enemy 0 at (4, -5.2), dist sqrt(43.04) = 6.5605, visible: its row starts with ally 0's
    # heal bit. Enemy 2 is dead, so its row stays zero although ally 2's heal bit is 1; enemy 3
    # (dist 11.7) and enemy 11 (dist sqrt(9 + 84.64) = 9.677) are out of sight.
    d_e0 = math.sqrt(16 + 5.2**2)
    d_a2 = math.sqrt(4 + 5.2**2)
    expected_9 = (
        [0, 1, 1, 1]
        + [1, d_e0 / 9, 4 / 9, -5.2 / 9, 0.5] + MARAUDER
        + Z8 * 11
        # ally rows 0..8: ally 0 at (0, -5.2), ally 2 at (2, -5.2)
        + [1, 5.2 / 9, 0, -5.2 / 9, 0.8] + MARAUDER
        + Z8
        + [1, d_a2 / 9, 2 / 9, -5.2 / 9, 0.8] + MARINE
        + Z8 * 6
        + [1.0] + MEDIVAC
    )  # fmt: skip
    np.testing.assert_allclose(obs[9], expected_9, atol=1e-6)
    # dead agents observe nothing
    assert not obs[[1, 3, 4, 5, 6, 7, 8]].any()


def test_mmm2_golden_masks():
    env = _mmm2_scene()
    avail = env._avail[0].astype(int)
    # Marauder: no-op 0, stop, 4 moves, attack enemies 0 (dist 4) and 11 (dist 5); enemy 3 (6.5) not
    assert avail[0].tolist() == [0, 1, 1, 1, 1, 1] + [1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1]
    # Marine at (12, 18): enemy 0 dist 2; enemy 3 at (-2, -6.5) dist 6.80; enemy 11 at (1, -4) dist 4.12
    assert avail[2].tolist() == [0, 1, 1, 1, 1, 1] + [1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1]
    # Medivac: slot 6 + j heals ally j: allies 0 and 2; never itself (j = 9) or j >= 10
    assert avail[9].tolist() == [0, 1, 0, 1, 1, 1] + [1, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0]
    for dead in (1, 3, 4, 5, 6, 7, 8):
        assert avail[dead].tolist() == [1] + [0] * 17


def test_mmm2_golden_state():
    env = _mmm2_scene()
    state = env._state[0]
    z7, z6 = [0.0] * 7, [0.0] * 6
    allies = (
        [0.8, 12 / 25, -6 / 32, 2 / 32] + MARAUDER  # cooldown / SMAC normaliser 25
        + z7
        + [0.8, 0, -4 / 32, 2 / 32] + MARINE
        + z7 * 6
        + [1.0, 60 / 200, -6 / 32, 7.2 / 32] + MEDIVAC  # the Medivac's second feature is energy / 200
    )  # fmt: skip
    enemies = (
        [0.5, -2 / 32, 2 / 32] + MARAUDER
        + z6 + z6
        + [1.0, -6 / 32, -4.5 / 32] + MARINE
        + z6 * 7
        + [0.5, -3 / 32, -2 / 32] + MEDIVAC
    )  # fmt: skip
    expected = allies + enemies + [0.0] * (10 * 18)  # no last actions after a reset
    assert len(expected) == 322
    np.testing.assert_allclose(state, expected, atol=1e-6)


@pytest.mark.parametrize("fix_type_bits", [False, True])
def test_mmm_type_bits_are_the_same_with_and_without_fix_type_bits(fix_type_bits):
    # §7.6: on MMM maps the enemy bit order is the allies' (Marauder, Marine, Medivac) in both modes;
    # fix_type_bits only changes stalkers_and_zealots maps
    env = BattleEnv("MMM", num_envs=1, spawn_jitter=0.0, fix_type_bits=fix_type_bits)
    step = env.reset(seed=0)
    state = step.state[0]
    ally_rows = state[: 10 * 7].reshape(10, 7)[:, 4:]
    enemy_rows = state[10 * 7 : 10 * 7 + 10 * 6].reshape(10, 6)[:, 3:]
    expected = [MARAUDER] * 2 + [MARINE] * 7 + [MEDIVAC]
    assert ally_rows.tolist() == expected
    assert enemy_rows.tolist() == expected
    # own block of every agent: HP then its type bits
    assert step.obs[0, :, -3:].tolist() == expected


def test_mmm_fix_type_bits_changes_nothing_in_obs_or_state():
    a = BattleEnv("MMM", num_envs=2, seed=4)
    b = BattleEnv("MMM", num_envs=2, seed=4, fix_type_bits=True)
    sa, sb = a.reset(seed=4), b.reset(seed=4)
    rng = np.random.default_rng(0)
    for _ in range(25):
        np.testing.assert_array_equal(sa.obs, sb.obs)
        np.testing.assert_array_equal(sa.state, sb.state)
        actions = (rng.random(sa.avail_actions.shape) * sa.avail_actions).argmax(axis=-1)
        sa, sb = a.step(actions), b.step(actions)
