"""SMAC v1 agent features (docs/reference/battle.md §7.3-§7.6): available actions, observations and the global state.

:class:`FeatureFlags` holds SMAC's observation/state flags; :class:`FeatureBuilder` computes the
sizes of §2.1 and writes masks, observations and states of all battles (or a subset) with
:func:`write_features`, the rules of §7.3-§7.5 written once as a compiled loop over
battles (big batches: blocks of battles on several threads, the same result bit for bit).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numba
import numpy as np

from depp_envs.battle.data.maps import BattleLayout
from depp_envs.battle.data.units import EFFECT_HEAL, UNIT_TABLE
from depp_envs.battle.engine.kernels import Switch, switches
from depp_envs.core import threads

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


#: per-slot data of the feature writer
SLOT_FEATURES = np.dtype(
    [
        ("hp_max", np.float64),
        ("shield_max", np.float64),  # 1 for units without shields
        ("cd_norm", np.float64),  # SMAC's cooldown normaliser
        ("uses_energy", np.bool_),  # the state's cooldown slot shows energy / 200
        ("is_healer", np.bool_),
    ],
    align=True,
)
#: one cell of the map [cy, cx]: SMAC's pathing grid (1.0 walkable) and the terrain height feature
CELL_FEATURES = np.dtype([("pathing", np.float64), ("height", np.float64)], align=True)
#: the flags and sizes of the feature writer (a one-element array)
FEATURE_SETTINGS = np.dtype(
    [
        ("n_agents", np.int64),
        ("grid_step", np.int64),  # int(move_amount): cells between the pathing / height features
        ("episode_limit", np.float64),
        ("half_move", np.float64),  # half the move amount: the move mask looks at the cell that far away
        ("obs_all_health", np.bool_),
        ("own_health", np.bool_),  # obs_own_health or obs_all_health
        ("ally_protoss", np.bool_),
        ("enemy_protoss", np.bool_),
        ("obs_last_action", np.bool_),
        ("obs_timestep_number", np.bool_),
        ("state_last_action", np.bool_),
        ("state_timestep_number", np.bool_),
    ],
    align=True,
)
#: the 8 cells of the pathing / height features around the agent, in units of grid_step
GRID_OFFSETS = ((0, 2), (0, -2), (2, 0), (-2, 0), (1, 1), (-1, -1), (1, -1), (-1, 1))


class FeatureBuilder:
    """Writes SMAC's masks, observations and states of a :class:`~depp_envs.battle.engine.sim.BattleSim`."""

    def __init__(self, layout: BattleLayout, flags: FeatureFlags, episode_limit: int) -> None:
        self.layout = layout
        self.flags = flags
        self.sizes = feature_sizes(layout, flags)
        self.episode_limit = int(episode_limit)
        nA, U = layout.n_agents, layout.n_units
        t = layout.type_ids
        tb = layout.unit_type_bits
        self.type_bits = np.zeros((U, tb), dtype=np.float32)
        if tb:
            self.type_bits[np.arange(U), layout.bit_index] = 1.0
        is_healer = UNIT_TABLE.effect[t] == EFFECT_HEAL
        self.slot_features = np.zeros(U, dtype=SLOT_FEATURES)
        self.slot_features["hp_max"] = UNIT_TABLE.hp[t]
        self.slot_features["shield_max"] = np.where(UNIT_TABLE.shield[t] > 0, UNIT_TABLE.shield[t], 1.0)
        self.slot_features["cd_norm"] = UNIT_TABLE.cooldown_normaliser[t]
        self.slot_features["uses_energy"] = UNIT_TABLE.energy_max[t] > 0
        self.slot_features["is_healer"] = is_healer
        self.cells = np.zeros(layout.terrain.pathing.shape, dtype=CELL_FEATURES)
        self.cells["pathing"] = layout.terrain.pathing
        self.cells["height"] = layout.terrain.height
        self.settings = np.zeros(1, dtype=FEATURE_SETTINGS)
        settings = {
            "n_agents": nA,
            "grid_step": int(flags.move_amount),
            "episode_limit": float(self.episode_limit),
            "half_move": float(flags.move_amount) / 2.0,
            "obs_all_health": flags.obs_all_health,
            "own_health": flags.obs_own_health or flags.obs_all_health,
            "ally_protoss": layout.races[0] == "P",
            "enemy_protoss": layout.races[1] == "P",
            "obs_last_action": flags.obs_last_action,
            "obs_timestep_number": flags.obs_timestep_number,
            "state_last_action": flags.state_last_action,
            "state_timestep_number": flags.state_timestep_number,
        }
        for name, value in settings.items():
            self.settings[name] = value
        #: the writer's switches (:func:`write_features`): the parts this env has
        self.switches = switches(
            healers=bool(is_healer[:nA].any()),
            pathing_grid=flags.obs_pathing_grid,
            terrain_height=flags.obs_terrain_height,
            obs_as_state=flags.obs_instead_of_state,
        )
        self._all_rows: np.ndarray | None = None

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
        """Write masks, observations, states and agent liveness of battles ``sel`` (None: all; indices or a mask)."""
        if sel is None:
            if self._all_rows is None or self._all_rows.size != sim.num_envs:
                self._all_rows = np.arange(sim.num_envs, dtype=np.int64)
            rows = self._all_rows
        else:
            sel = np.asarray(sel)
            rows = np.flatnonzero(sel) if sel.dtype == bool else sel.astype(np.int64, copy=False)
        args = (sim.units, last_action, episode_step, self.slot_features, self.type_bits, self.cells, self.settings)
        args += (obs_out, state_out, avail_out, alive_out, rows)
        U = sim.n_units
        n = rows.size
        blocks = threads.blocks_for_units(n, U, FEATURES_THREADED_MIN_UNITS)
        threads.run_in_blocks(lambda first, last: write_features(*args, first, last, **self.switches), n, blocks)


#: the writer splits its battles over several threads from this many units in all (battles x units) on
FEATURES_THREADED_MIN_UNITS = 4096

_jit = numba.njit(cache=True, nogil=True)
_inner = numba.njit(cache=True, nogil=True, no_cpython_wrapper=True)  # called from compiled code only


@_inner
def _inside(cells: np.ndarray, cx: int, cy: int) -> bool:
    return cx >= 0 and cx < cells.shape[1] and cy >= 0 and cy < cells.shape[0]


@_jit
def write_features(s: np.ndarray, last_action: np.ndarray, steps: np.ndarray, ft: np.ndarray, type_bits: np.ndarray,
                   cells: np.ndarray, settings: np.ndarray, obs: np.ndarray, state: np.ndarray, avail: np.ndarray,
                   alive_out: np.ndarray, rows: np.ndarray, first: int, last: int, healers: Switch = None,
                   pathing_grid: Switch = None, terrain_height: Switch = None, obs_as_state: Switch = None) -> None:  # fmt: skip
    """Masks (§7.3), observations (§7.4), the state (§7.5) and agent liveness of the battles
    ``rows[first:last]``, one battle ``b`` at a time (one compiled function: a per-battle function
    called from a loop cost about 0.4 s more to compile in the first process after an install).

    The switches (:data:`~depp_envs.battle.engine.kernels.Switch`, made by
    :func:`~depp_envs.battle.engine.kernels.switches`) are True where the env has them and None
    where it has not (numba then leaves their code out): ``healers`` (some agent heals),
    ``pathing_grid`` and ``terrain_height`` (the flags ``obs_pathing_grid`` and
    ``obs_terrain_height``), ``obs_as_state`` (``obs_instead_of_state``).

    ``s`` is the engine's ``(B, U)`` unit records (:data:`depp_envs.battle.engine.kernels.UNIT_STATE`).
    Every value is a float64 expression (a bool factor as 1.0 / 0.0) rounded once to float32.
    """
    cfg = settings[0]
    U = s.shape[1]
    nA = cfg.n_agents
    nE = U - nA
    all_h, own_h, sa, se = cfg.obs_all_health, cfg.own_health, cfg.ally_protoss, cfg.enemy_protoss
    tb = type_bits.shape[1]
    n_act = avail.shape[2]
    er = 4 + tb + (1 + int(se)) * int(all_h)
    ar = 4 + tb + (1 + int(sa)) * int(all_h) + n_act * int(cfg.obs_last_action)
    inv_sight = 1.0 / SIGHT_RANGE
    half = cfg.half_move
    # the settings as locals: the compiler then keeps them in registers across the stores below
    grid_step = cfg.grid_step
    obs_last_action = cfg.obs_last_action
    obs_timestep = cfg.obs_timestep_number
    health = np.empty(U)  # each unit's HP and shield fractions, once per battle
    shield_frac = np.empty(U)
    for k in range(first, last):
        b = rows[k]
        ts = steps[b] / cfg.episode_limit
        for u in range(U):  # each fraction once per unit: the rows below read them nA times
            health[u] = s[b, u].hp / ft[u].hp_max
            shield_frac[u] = s[b, u].shield / ft[u].shield_max  # shield_max is 1 for units without shields
        for i in range(nA):
            me = s[b, i].alive
            fme = 1.0 if me else 0.0
            alive_out[b, i] = me
            ax = s[b, i].x
            ay = s[b, i].y
            # ---- available actions (§7.3)
            avail[b, i, 0] = not me
            avail[b, i, 1] = me
            cxi = np.int64(np.floor(ax))
            cyi = np.int64(np.floor(ay))
            for d in range(4):
                if d == 0:
                    qx, qy = cxi, np.int64(np.floor(ay + half))
                elif d == 1:
                    qx, qy = cxi, np.int64(np.floor(ay - half))
                elif d == 2:
                    qx, qy = np.int64(np.floor(ax + half)), cyi
                else:
                    qx, qy = np.int64(np.floor(ax - half)), cyi
                avail[b, i, 2 + d] = _inside(cells, qx, qy) and cells[qy, qx].pathing > 0.0 and me
            healer = False  # the attack slots of everyone else: with the enemy rows below
            if healers is not None:
                healer = ft[i].is_healer
            if healer:  # a healer's slot 6 + j is ally j: alive, not a healer, within 6 (full HP allowed)
                for e in range(nE):
                    avail[b, i, N_BASE_ACTIONS + e] = False
                for j in range(min(nA, nE)):
                    dx = s[b, j].x - ax
                    dy = s[b, j].y - ay
                    near = np.sqrt(dx * dx + dy * dy) <= SHOOT_RANGE
                    avail[b, i, N_BASE_ACTIONS + j] = near and s[b, j].alive and not ft[j].is_healer and me
            # ---- observation (§7.4)
            for k in range(obs.shape[2]):
                obs[b, i, k] = 0.0
            for d in range(4):
                obs[b, i, d] = 1.0 if avail[b, i, 2 + d] else 0.0
            col = 4
            if pathing_grid is not None:  # 1 off the map
                for k in range(8):
                    gx = cxi + GRID_OFFSETS[k][0] * grid_step
                    gy = cyi + GRID_OFFSETS[k][1] * grid_step
                    v = cells[gy, gx].pathing if _inside(cells, gx, gy) else 1.0
                    obs[b, i, col + k] = np.float32(v) * np.float32(fme)
                col += 8
            if terrain_height is not None:  # 1 off the map
                for k in range(8):
                    gx = cxi + GRID_OFFSETS[k][0] * grid_step
                    gy = cyi + GRID_OFFSETS[k][1] * grid_step
                    v = cells[gy, gx].height if _inside(cells, gx, gy) else 1.0
                    obs[b, i, col + k] = np.float32(v) * np.float32(fme)
                v = cells[cyi, cxi].height if _inside(cells, cxi, cyi) else 1.0
                obs[b, i, col + 8] = np.float32(v) * np.float32(fme)
                col += 9
            # enemy rows
            for e in range(nE):
                u = nA + e
                dx = s[b, u].x - ax
                dy = s[b, u].y - ay
                dist = np.sqrt(dx * dx + dy * dy)
                live = s[b, u].alive and me
                if not healer:
                    avail[b, i, N_BASE_ACTIONS + e] = dist <= SHOOT_RANGE and live
                vis = 1.0 if (dist < SIGHT_RANGE and live) else 0.0
                r = col + e * er
                obs[b, i, r] = 1.0 if (avail[b, i, N_BASE_ACTIONS + e] and vis > 0.0) else 0.0  # a heal bit shows in a visible enemy's row
                obs[b, i, r + 1] = np.float32(dist * inv_sight * vis)
                obs[b, i, r + 2] = np.float32(dx * inv_sight * vis)
                obs[b, i, r + 3] = np.float32(dy * inv_sight * vis)
                k = r + 4
                if all_h:
                    obs[b, i, k] = np.float32(health[u] * vis)
                    k += 1
                    if se:
                        obs[b, i, k] = np.float32(shield_frac[u] * vis)
                        k += 1
                for t in range(tb):
                    obs[b, i, k + t] = type_bits[u, t] * np.float32(vis)
            col += nE * er
            # ally rows (the other allies in ascending slot order)
            m = 0
            for j in range(nA):
                if j == i:
                    continue
                dx = s[b, j].x - ax
                dy = s[b, j].y - ay
                dist = np.sqrt(dx * dx + dy * dy)
                vis = 1.0 if (dist < SIGHT_RANGE and s[b, j].alive and me) else 0.0
                r = col + m * ar
                m += 1
                obs[b, i, r] = vis
                obs[b, i, r + 1] = np.float32(dist * inv_sight * vis)
                obs[b, i, r + 2] = np.float32(dx * inv_sight * vis)
                obs[b, i, r + 3] = np.float32(dy * inv_sight * vis)
                k = r + 4
                if all_h:
                    obs[b, i, k] = np.float32(health[j] * vis)
                    k += 1
                    if sa:
                        obs[b, i, k] = np.float32(shield_frac[j] * vis)
                        k += 1
                for t in range(tb):
                    obs[b, i, k + t] = type_bits[j, t] * np.float32(vis)
                k += tb
                if obs_last_action:
                    for a in range(n_act):
                        obs[b, i, k + a] = last_action[b, j, a] * np.float32(vis)
            col += (nA - 1) * ar
            # own block
            if own_h:
                obs[b, i, col] = np.float32(health[i])
                col += 1
                if sa:
                    obs[b, i, col] = np.float32(shield_frac[i])
                    col += 1
            for t in range(tb):
                obs[b, i, col + t] = type_bits[i, t] * np.float32(fme)
            col += tb
            if obs_timestep:  # after SMAC's reserved own slot, always 0
                obs[b, i, col + 1] = np.float32(ts * fme)
        # ---- state (§7.5)
        if obs_as_state is not None:
            width = obs.shape[2]
            for i in range(nA):
                for k in range(width):
                    state[b, i * width + k] = obs[b, i, k]
            continue
        for k in range(state.shape[1]):
            state[b, k] = 0.0
        w = 4 + int(sa) + tb
        for i in range(nA):
            fa = 1.0 if s[b, i].alive else 0.0
            r = i * w
            state[b, r] = np.float32(health[i])
            c = s[b, i].cooldown
            cd = s[b, i].energy / 200.0 if ft[i].uses_energy else (c if c > 0.0 else 0.0) / ft[i].cd_norm
            state[b, r + 1] = np.float32(cd * fa)
            state[b, r + 2] = np.float32((s[b, i].x - 16.0) / 32.0 * fa)
            state[b, r + 3] = np.float32((s[b, i].y - 16.0) / 32.0 * fa)
            if sa:
                state[b, r + 4] = np.float32(shield_frac[i])
            for t in range(tb):
                state[b, r + 4 + int(sa) + t] = type_bits[i, t] * np.float32(fa)
        off = nA * w
        we = 3 + int(se) + tb
        for e in range(nE):
            u = nA + e
            fa = 1.0 if s[b, u].alive else 0.0
            r = off + e * we
            state[b, r] = np.float32(health[u])
            state[b, r + 1] = np.float32((s[b, u].x - 16.0) / 32.0 * fa)
            state[b, r + 2] = np.float32((s[b, u].y - 16.0) / 32.0 * fa)
            if se:
                state[b, r + 3] = np.float32(shield_frac[u])
            for t in range(tb):
                state[b, r + 3 + int(se) + t] = type_bits[u, t] * np.float32(fa)
        off += nE * we
        if cfg.state_last_action:
            for i in range(nA):
                for a in range(n_act):
                    state[b, off + i * n_act + a] = last_action[b, i, a]
            off += nA * n_act
        if cfg.state_timestep_number:
            state[b, off] = np.float32(ts)
