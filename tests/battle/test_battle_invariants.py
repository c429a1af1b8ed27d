"""Invariants on all 23 maps under the random policy (docs/reference/battle.md §9 A10, §7.3-§7.8).

Every copy of a batch plays uniformly random available actions with auto-reset until each copy
has finished at least ``n_episodes / B`` episodes; after every step the checks below are made on
the engine's state and on the returned arrays. The expected masks and zero rows are recomputed
here from the unit positions and the spec's rules (§7.3: attack within 6, inclusive; move cell one
unit ahead on the pathing grid; §7.4: sight 9, strict), not read from the feature code.

- sizes: obs, state and n_actions equal the §2.1 table;
- HP, shields and energy within [0, max]; dead units have HP and shield 0 and stay dead until
  their battle is reset; ground centres on pathing cells, cliff-walker centres on pathing or
  cliff cells, every unit inside the map;
- dead agents: zero observation, zero state row, mask [1, 0, ...]; alive agents: no-op 0, stop 1,
  move and attack bits as recomputed; rows of dead or out-of-sight units are zero;
- obs within [-1, 1], state within [-1, 2] (the observation / state spaces), all finite;
- 0 <= reward <= 20 per step (the normalised maximum); an episode ends no later than its limit
  and is truncated exactly at the limit; terminated and truncated never both; a won episode
  returns at least the scaled win bonus.
"""

from __future__ import annotations

import numpy as np
import pytest
from battle_policies import random_available
from test_battle_sizes import SPEC_TABLE

from depp_envs.battle import BattleEnv
from depp_envs.battle.data.units import AIR, CLIFF_WALKER, EFFECT_HEAL, UNIT_TABLE

ALL_MAPS = sorted(SPEC_TABLE)


def _expected_masks(env, sim):
    """§7.3 recomputed from positions: [B, nA, nAct] bool."""
    nA, nE = env.n_agents, env.n_enemies
    B = sim.num_envs
    x, y, alive = sim.x, sim.y, sim.alive
    grid = env.layout.terrain.pathing  # [cy, cx]
    out = np.zeros((B, nA, 6 + nE), dtype=bool)
    a_alive = alive[:, :nA]
    out[:, :, 0] = ~a_alive
    out[:, :, 1] = a_alive
    ax, ay = x[:, :nA], y[:, :nA]

    def walkable(px, py):
        cx, cy = np.floor(px).astype(int), np.floor(py).astype(int)
        inside = (cx >= 0) & (cx < 32) & (cy >= 0) & (cy < 32)
        return inside & grid[np.clip(cy, 0, 31), np.clip(cx, 0, 31)]

    out[:, :, 2] = walkable(ax, ay + 1.0) & a_alive
    out[:, :, 3] = walkable(ax, ay - 1.0) & a_alive
    out[:, :, 4] = walkable(ax + 1.0, ay) & a_alive
    out[:, :, 5] = walkable(ax - 1.0, ay) & a_alive
    healer = UNIT_TABLE.effect[env.layout.type_ids[:nA]] == EFFECT_HEAL
    for i in range(nA):
        if healer[i] and env.layout.map_type == "MMM":
            n = min(nA, nE)
            d = np.hypot(x[:, :n] - ax[:, i : i + 1], y[:, :n] - ay[:, i : i + 1])
            ok = (d <= 6.0) & alive[:, :n] & ~healer[None, :n]
        else:
            n = nE
            d = np.hypot(x[:, nA:] - ax[:, i : i + 1], y[:, nA:] - ay[:, i : i + 1])
            ok = (d <= 6.0) & alive[:, nA:]
        out[:, i, 6 : 6 + n] = ok & a_alive[:, i : i + 1]
    return out


def check_map(map_name: str, n_episodes: int, B: int, seed: int) -> int:
    n_a, n_e, limit, n_act, obs_size, state_size, max_reward = SPEC_TABLE[map_name]
    env = BattleEnv(map_name, num_envs=B, seed=seed)
    sim = env.sim
    assert (env.n_agents, env.n_enemies, env.n_actions, env.obs_dim, env.state_dim) == (n_a, n_e, n_act, obs_size, state_size)
    U = n_a + n_e
    lay = env.layout
    terrain = lay.terrain
    walker = (sim.mobility == CLIFF_WALKER)[None, :]
    air = (sim.mobility == AIR)[None, :]
    ground_ok, walker_ok = terrain.pathing, terrain.pathing | terrain.cliff
    tb = lay.unit_type_bits
    sa, se = int(lay.races[0] == "P"), int(lay.races[1] == "P")
    ally_w, enemy_w = 4 + sa + tb, 3 + se + tb
    enemy_row, ally_row = 4 + tb + 1 + se, 4 + tb + 1 + sa
    win_floor = 200.0 / (max_reward / 20.0)
    rng = np.random.default_rng(seed)
    step = env.reset()
    prev_alive = sim.alive.copy()
    length = np.zeros(B, dtype=np.int64)
    finished = np.zeros(B, dtype=np.int64)
    per_copy = -(-n_episodes // B)
    episodes = 0
    while (finished < per_copy).any():
        step = env.step(random_available(step.avail_actions, rng))
        length += 1
        done = step.terminated | step.truncated
        # ---- shapes and ranges of the returned arrays
        assert step.obs.shape == (B, n_a, obs_size) and step.state.shape == (B, state_size)
        assert step.avail_actions.shape == (B, n_a, n_act)
        assert np.isfinite(step.obs).all() and np.isfinite(step.state).all()
        assert step.obs.min() >= -1.0 and step.obs.max() <= 1.0
        assert step.state.min() >= -1.0 and step.state.max() <= 2.0
        assert np.isfinite(step.reward).all() and (step.reward >= 0.0).all() and (step.reward <= 20.0 + 1e-6).all()
        assert not (step.terminated & step.truncated).any()
        # ---- episode length: at most the limit, truncation exactly there
        assert (length <= limit).all()
        assert (length[step.truncated] == limit).all()
        won = step.info["battle_won"] & done
        assert (step.info["episode_return"][won] >= win_floor - 1e-6).all()
        # ---- engine state (after auto-reset for the copies that finished: a fresh spawn)
        hp, shield, alive = sim.hp, sim.shield, sim.alive
        assert ((hp >= 0.0) & (hp <= sim.hp_max)).all()
        assert ((shield >= 0.0) & (shield <= sim.shield_max)).all()
        assert ((sim.energy >= 0.0) & (sim.energy <= 200.0)).all()
        assert (hp[~alive] == 0.0).all() and (shield[~alive] == 0.0).all()
        assert (hp[alive] > 0.0).all()
        assert not (alive & ~prev_alive)[~done].any(), "a dead unit came back to life"
        x, y = sim.x, sim.y
        assert ((x >= 0.0) & (x < 32.0) & (y >= 0.0) & (y < 32.0)).all()
        cx, cy = np.floor(x).astype(int), np.floor(y).astype(int)
        on_cell = np.where(walker, walker_ok[cy, cx], ground_ok[cy, cx]) | air
        assert on_cell[alive].all(), "a unit stands on a cell it may not enter"
        # ---- masks (§7.3) and liveness
        np.testing.assert_array_equal(step.avail_actions, _expected_masks(env, sim))
        a_alive = alive[:, :n_a]
        np.testing.assert_array_equal(step.agent_alive, a_alive)
        # ---- observations (§7.4): dead agents see nothing; rows of dead / unseen units are zero
        assert not step.obs[~a_alive].any()
        d = np.hypot(x[:, None, :] - x[:, :n_a, None], y[:, None, :] - y[:, :n_a, None])  # (B, nA, U)
        seen = (d < 9.0) & alive[:, None, :] & a_alive[:, :, None]
        e_rows = step.obs[:, :, 4 : 4 + n_e * enemy_row].reshape(B, n_a, n_e, enemy_row)
        assert not e_rows[~seen[:, :, n_a:]].any()
        assert (e_rows[seen[:, :, n_a:]][:, 1] > 0.0).all()  # visible rows hold a distance
        if n_a > 1:
            others = np.array([[j for j in range(n_a) if j != i] for i in range(n_a)])
            a_rows = step.obs[:, :, 4 + n_e * enemy_row : 4 + n_e * enemy_row + (n_a - 1) * ally_row]
            a_rows = a_rows.reshape(B, n_a, n_a - 1, ally_row)
            seen_a = seen[:, np.arange(n_a)[:, None], others]
            assert not a_rows[~seen_a].any()
            assert (a_rows[seen_a][:, 0] == 1.0).all()
        # ---- state (§7.5): rows of dead units are zero
        s_ally = step.state[:, : n_a * ally_w].reshape(B, n_a, ally_w)
        s_enemy = step.state[:, n_a * ally_w : n_a * ally_w + n_e * enemy_w].reshape(B, n_e, enemy_w)
        assert not s_ally[~a_alive].any() and not s_enemy[~alive[:, n_a:]].any()
        np.testing.assert_allclose(s_ally[..., 0][a_alive], (hp[:, :n_a] / sim.hp_max[:n_a])[a_alive], atol=1e-6)
        # ---- final arrays of the finished episodes: dead agents there have zero obs and only no-op
        if done.any():
            f_alive = step.info["final_agent_alive"][done]
            assert not step.info["final_obs"][done][~f_alive].any()
            f_avail = step.info["final_avail_actions"][done]
            assert f_avail[~f_alive][:, 0].all() and not f_avail[~f_alive][:, 1:].any()
            dead_a = (~f_alive).sum(axis=1)
            np.testing.assert_array_equal(step.info["dead_allies"][done], dead_a)
        assert (step.info["dead_allies"] <= n_a).all() and (step.info["dead_enemies"] <= U - n_a).all()
        episodes += int((done & (finished < per_copy)).sum())
        finished += done
        length[done] = 0
        prev_alive = alive.copy()
    assert episodes == per_copy * B
    return episodes


@pytest.mark.parametrize("map_name", ALL_MAPS)
def test_invariants_two_episodes_per_map(map_name):
    assert check_map(map_name, n_episodes=2, B=2, seed=17) == 2


@pytest.mark.slow
@pytest.mark.parametrize("map_name", ALL_MAPS)
def test_invariants_twenty_episodes_per_map(map_name):
    assert check_map(map_name, n_episodes=20, B=10, seed=23) == 20
