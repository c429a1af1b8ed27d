"""SMAC v1 agent features (docs/reference/battle.md §7.3-§7.6): available actions, observations and the global state.

:class:`FeatureFlags` holds SMAC's observation/state flags; :class:`FeatureBuilder` computes the
sizes of §2.1 and writes masks, observations and states for all battles (or a subset) at once.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from depp_envs.battle.data.maps import BattleLayout
from depp_envs.battle.data.units import EFFECT_HEAL, UNIT_TABLE
from depp_envs.battle.engine import compiled

if TYPE_CHECKING:
    from depp_envs.battle.engine.sim import BattleSim

SHOOT_RANGE = 6.0  # SMAC's attack-availability range, the same for every unit (§7.3)
SIGHT_RANGE = 9.0  # SMAC's observation range (§7.4)
N_BASE_ACTIONS = 6  # no-op, stop, 4 moves


@dataclass(frozen=True)
class FeatureFlags:
    """SMAC's observation and state flags (docs/reference/battle.md §7.9) with SMAC's defaults."""

    obs_all_health: bool = True
    obs_own_health: bool = True
    obs_last_action: bool = False
    obs_pathing_grid: bool = False
    obs_terrain_height: bool = False
    obs_instead_of_state: bool = False
    obs_timestep_number: bool = False
    state_last_action: bool = True
    state_timestep_number: bool = False
    move_amount: float = 2


@dataclass(frozen=True)
class FeatureSizes:
    """Block sizes of one observation and of the state (docs/reference/battle.md §2.1 formulas)."""

    n_actions: int
    move: int
    enemy_row: int
    ally_row: int
    own: int
    obs: int
    state: int


def feature_sizes(layout: BattleLayout, flags: FeatureFlags) -> FeatureSizes:
    """The §2.1 size formulas for a layout and a flag combination."""
    nA, nE, tb = layout.n_agents, layout.n_enemies, layout.unit_type_bits
    n_act = N_BASE_ACTIONS + nE
    sa = int(layout.races[0] == "P")
    se = int(layout.races[1] == "P")
    all_h = int(flags.obs_all_health)
    own_h = int(flags.obs_own_health or flags.obs_all_health)
    ts = int(flags.obs_timestep_number)
    move = 4 + 8 * int(flags.obs_pathing_grid) + 9 * int(flags.obs_terrain_height)
    enemy_row = 4 + tb + (1 + se) * all_h
    ally_row = 4 + tb + (1 + sa) * all_h + n_act * int(flags.obs_last_action)
    own = tb + (1 + sa) * own_h + ts
    obs = move + nE * enemy_row + (nA - 1) * ally_row + own + ts
    if flags.obs_instead_of_state:
        state = nA * obs
    else:
        state = nA * (4 + sa + tb) + nE * (3 + se + tb) + nA * n_act * int(flags.state_last_action) + int(flags.state_timestep_number)
    return FeatureSizes(n_act, move, enemy_row, ally_row, own, obs, state)


def _split(a: np.ndarray, start: int, rows: int, width: int) -> np.ndarray:
    """The view ``a[:, :, start:start + rows*width]`` reshaped to ``(B, N, rows, width)``."""
    view = a[:, :, start : start + rows * width].reshape(a.shape[0], a.shape[1], rows, width)
    assert rows == 0 or np.shares_memory(view, a)
    return view


class FeatureBuilder:
    """Writes SMAC's masks, observations and states of a :class:`~depp_envs.battle.engine.sim.BattleSim`."""

    def __init__(self, layout: BattleLayout, flags: FeatureFlags, episode_limit: int) -> None:
        self.layout = layout
        self.flags = flags
        self.sizes = feature_sizes(layout, flags)
        self.episode_limit = int(episode_limit)
        nA, nE, U = layout.n_agents, layout.n_enemies, layout.n_units
        self.nA, self.nE, self.U = nA, nE, U
        self.ally_protoss = layout.races[0] == "P"
        self.enemy_protoss = layout.races[1] == "P"
        t = layout.type_ids
        self.hp_max = UNIT_TABLE.hp[t]
        self.shield_max = np.where(UNIT_TABLE.shield[t] > 0, UNIT_TABLE.shield[t], 1.0)
        tb = layout.unit_type_bits
        self.type_bits = np.zeros((U, tb), dtype=np.float32)
        if tb:
            self.type_bits[np.arange(U), layout.bit_index] = 1.0
        # state cooldown feature: SMAC's normaliser; energy / max energy for units with energy (Medivac)
        self.cd_norm = UNIT_TABLE.cooldown_normaliser[t]
        self.uses_energy = UNIT_TABLE.energy_max[t] > 0
        self.is_healer = UNIT_TABLE.effect[t] == EFFECT_HEAL
        self.healers = np.flatnonzero(self.is_healer[:nA])
        self.others = np.array([[j for j in range(nA) if j != i] for i in range(nA)], dtype=np.int64).reshape(nA, nA - 1)
        #: the compiled writer covers these flags (no grid/height features, no ally healer, own state)
        self.compiled_ok = not (flags.obs_pathing_grid or flags.obs_terrain_height or flags.obs_instead_of_state) and not self.healers.size
        self._compiled_ints = np.array(
            [
                nA,
                flags.obs_all_health,
                flags.obs_own_health or flags.obs_all_health,
                self.ally_protoss,
                self.enemy_protoss,
                flags.obs_last_action,
                flags.obs_timestep_number,
                flags.state_last_action,
                flags.state_timestep_number,
                self.episode_limit,
            ],
            dtype=np.int64,
        )
        self._all_rows: np.ndarray | None = None
        m = int(flags.move_amount)
        self.grid_offsets = np.array([(0, 2 * m), (0, -2 * m), (2 * m, 0), (-2 * m, 0), (m, m), (-m, -m), (m, -m), (-m, m)], dtype=np.int64)

    def write(
        self,
        sim: BattleSim,
        sel: np.ndarray | None,
        obs_out: np.ndarray,
        state_out: np.ndarray,
        avail_out: np.ndarray,
        alive_out: np.ndarray,
        last_action: np.ndarray,
        episode_step: np.ndarray,
    ) -> None:
        """Write masks, observations, states and agent liveness of battles ``sel`` (None: all)."""
        if sim._use_numba and self.compiled_ok and (sel is None or (isinstance(sel, np.ndarray) and sel.dtype.kind in "iu")):
            if sel is None:
                if self._all_rows is None or self._all_rows.size != sim.num_envs:
                    self._all_rows = np.arange(sim.num_envs, dtype=np.int64)
                rows = self._all_rows
            else:
                rows = sel.astype(np.int64, copy=False)
            compiled.write_features(
                sim.x,
                sim.y,
                sim.alive,
                sim.hp,
                sim.shield,
                sim.cooldown,
                sim.energy,
                last_action,
                episode_step,
                self.hp_max,
                self.shield_max,
                self.type_bits,
                self.cd_norm,
                self.uses_energy,
                self.layout.terrain._pathing_pad,
                self._compiled_ints,
                float(self.flags.move_amount) / 2.0,
                rows,
                obs_out,
                state_out,
                avail_out,
                alive_out,
            )
            return
        fl, sz = self.flags, self.sizes
        nA, nE = self.nA, self.nE
        terrain = self.layout.terrain

        def pick(a: np.ndarray) -> np.ndarray:
            return a if sel is None else a[sel]

        x, y, alive = pick(sim.x), pick(sim.y), pick(sim.alive)
        hp, shield, cd, energy = pick(sim.hp), pick(sim.shield), pick(sim.cooldown), pick(sim.energy)
        la, steps = pick(last_action), pick(episode_step)
        Bs = x.shape[0]
        agent_alive = alive[:, :nA]
        ax, ay = x[:, :nA], y[:, :nA]
        dx = x[:, None, :] - ax[:, :, None]  # (Bs, nA, U): other - own
        dy = y[:, None, :] - ay[:, :, None]
        dist = np.sqrt(dx * dx + dy * dy)
        visible = (dist < SIGHT_RANGE) & alive[:, None, :] & agent_alive[:, :, None]

        # ---- available actions (§7.3)
        avail = np.zeros((Bs, nA, sz.n_actions), dtype=bool) if sel is not None else avail_out
        avail[:, :, 0] = ~agent_alive
        avail[:, :, 1] = agent_alive
        half = fl.move_amount / 2.0
        cx = np.floor(ax).astype(np.int64)
        cy = np.floor(ay).astype(np.int64)
        avail[:, :, 2] = terrain.walkable_cells(cx, np.floor(ay + half).astype(np.int64)) & agent_alive
        avail[:, :, 3] = terrain.walkable_cells(cx, np.floor(ay - half).astype(np.int64)) & agent_alive
        avail[:, :, 4] = terrain.walkable_cells(np.floor(ax + half).astype(np.int64), cy) & agent_alive
        avail[:, :, 5] = terrain.walkable_cells(np.floor(ax - half).astype(np.int64), cy) & agent_alive
        attackable = (dist[:, :, nA:] <= SHOOT_RANGE) & alive[:, None, nA:] & agent_alive[:, :, None]
        if self.healers.size:
            # §7.3: a healer's slot 6 + j is ally j (alive, not a healer, within 6; full HP allowed)
            h = self.healers
            n = min(nA, nE)
            healable = (dist[:, h, :n] <= SHOOT_RANGE) & (alive[:, None, :n] & ~self.is_healer[None, None, :n])
            attackable[:, h, :] = False
            attackable[:, h, :n] = healable & agent_alive[:, h, None]
        avail[:, :, N_BASE_ACTIONS:] = attackable

        # ---- observations (§7.4)
        obs = np.empty((Bs, nA, sz.obs), dtype=np.float32) if sel is not None else obs_out
        obs.fill(0.0)
        col = 0
        obs[:, :, 0:4] = avail[:, :, 2:6]
        col = 4
        if fl.obs_pathing_grid or fl.obs_terrain_height:
            gx = cx[:, :, None] + self.grid_offsets[None, None, :, 0]
            gy = cy[:, :, None] + self.grid_offsets[None, None, :, 1]
            live = agent_alive[:, :, None]
            if fl.obs_pathing_grid:
                obs[:, :, col : col + 8] = terrain.pathing_feature(gx, gy) * live
                col += 8
            if fl.obs_terrain_height:
                obs[:, :, col : col + 8] = terrain.height_feature(gx, gy) * live
                obs[:, :, col + 8] = terrain.height_feature(cx, cy) * agent_alive
                col += 9
        health = hp / self.hp_max
        shield_frac = shield / self.shield_max
        inv_sight = 1.0 / SIGHT_RANGE
        # enemy rows
        er = sz.enemy_row
        rows = _split(obs, col, nE, er)
        vis_e = visible[:, :, nA:]
        # zero rows for invisible enemies (§7.4): a healer's heal bit of ally j only shows in a visible enemy j's row
        rows[..., 0] = attackable & vis_e if self.healers.size else attackable
        rows[..., 1] = dist[:, :, nA:] * inv_sight * vis_e
        rows[..., 2] = dx[:, :, nA:] * inv_sight * vis_e
        rows[..., 3] = dy[:, :, nA:] * inv_sight * vis_e
        k = 4
        if fl.obs_all_health:
            rows[..., k] = health[:, None, nA:] * vis_e
            k += 1
            if self.enemy_protoss:
                rows[..., k] = shield_frac[:, None, nA:] * vis_e
                k += 1
        tb = self.layout.unit_type_bits
        if tb:
            rows[..., k : k + tb] = self.type_bits[None, None, nA:, :] * vis_e[..., None]
        col += nE * er
        # ally rows (the other allies in ascending id order)
        ar = sz.ally_row
        if nA > 1:
            rows = _split(obs, col, nA - 1, ar)
            ii = np.arange(nA)[:, None]
            oth = self.others
            vis_a = visible[:, ii, oth]  # (Bs, nA, nA-1)
            rows[..., 0] = vis_a
            rows[..., 1] = dist[:, ii, oth] * inv_sight * vis_a
            rows[..., 2] = dx[:, ii, oth] * inv_sight * vis_a
            rows[..., 3] = dy[:, ii, oth] * inv_sight * vis_a
            k = 4
            if fl.obs_all_health:
                rows[..., k] = health[:, oth] * vis_a
                k += 1
                if self.ally_protoss:
                    rows[..., k] = shield_frac[:, oth] * vis_a
                    k += 1
            if tb:
                rows[..., k : k + tb] = self.type_bits[oth] * vis_a[..., None]
                k += tb
            if fl.obs_last_action:
                rows[..., k : k + sz.n_actions] = la[:, oth] * vis_a[..., None]
        col += (nA - 1) * ar
        # own block
        if fl.obs_own_health or fl.obs_all_health:
            obs[:, :, col] = health[:, :nA]
            col += 1
            if self.ally_protoss:
                obs[:, :, col] = shield_frac[:, :nA]
                col += 1
        if tb:
            obs[:, :, col : col + tb] = self.type_bits[None, :nA, :] * agent_alive[:, :, None]
            col += tb
        if fl.obs_timestep_number:
            col += 1  # SMAC's reserved own slot, always 0
            obs[:, :, col] = (steps / self.episode_limit)[:, None] * agent_alive
            col += 1
        assert col == sz.obs

        # ---- state (§7.5)
        state = np.empty((Bs, sz.state), dtype=np.float32) if sel is not None else state_out
        if fl.obs_instead_of_state:
            state[...] = obs.reshape(Bs, -1)
        else:
            state.fill(0.0)
            sa = int(self.ally_protoss)
            w = 4 + sa + tb
            ally = state[:, : nA * w].reshape(Bs, nA, w)
            alive_a = agent_alive
            ally[..., 0] = health[:, :nA]
            cd_feat = np.where(self.uses_energy[:nA], energy[:, :nA] / 200.0, np.maximum(cd[:, :nA], 0.0) / self.cd_norm[:nA])
            ally[..., 1] = cd_feat * alive_a
            ally[..., 2] = (ax - 16.0) / 32.0 * alive_a
            ally[..., 3] = (ay - 16.0) / 32.0 * alive_a
            if sa:
                ally[..., 4] = shield_frac[:, :nA]
            if tb:
                ally[..., 4 + sa :] = self.type_bits[None, :nA] * alive_a[..., None]
            se = int(self.enemy_protoss)
            we = 3 + se + tb
            off = nA * w
            enemy = state[:, off : off + nE * we].reshape(Bs, nE, we)
            alive_e = alive[:, nA:]
            enemy[..., 0] = health[:, nA:]
            enemy[..., 1] = (x[:, nA:] - 16.0) / 32.0 * alive_e
            enemy[..., 2] = (y[:, nA:] - 16.0) / 32.0 * alive_e
            if se:
                enemy[..., 3] = shield_frac[:, nA:]
            if tb:
                enemy[..., 3 + se :] = self.type_bits[None, nA:] * alive_e[..., None]
            off += nE * we
            if fl.state_last_action:
                state[:, off : off + nA * sz.n_actions] = la.reshape(Bs, -1)
                off += nA * sz.n_actions
            if fl.state_timestep_number:
                state[:, off] = steps / self.episode_limit
                off += 1
            assert off == sz.state
        if sel is not None:
            obs_out[sel] = obs
            state_out[sel] = state
            avail_out[sel] = avail
            alive_out[sel] = agent_alive
        else:
            alive_out[...] = agent_alive
