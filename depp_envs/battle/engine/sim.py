"""The batched battle engine: B independent battles of one map, stepped tick by tick (docs/reference/battle.md §3-§6).

State is a record array of shape ``(B, U)`` (:data:`~depp_envs.battle.engine.kernels.UNIT_STATE`,
with one array view per field: ``sim.x``, ``sim.hp`` ...; allies first, then enemies; slots never
move, dead units stay in place with ``alive`` False). A tick (1/16 game second) runs the phases P1-P8 of §6
for every battle through :func:`depp_envs.battle.engine.kernels.tick`, the compiled rules written
once; :meth:`BattleSim.ticks` is the one place that decides how a batch is run (one call over all
battles, or blocks of battles on several threads for big batches, with the same result bit for
bit). Reset and the translation of agent actions into orders (§7.2) are vectorised numpy here.
Per-type data are gathered from the unit table (:mod:`depp_envs.battle.data.units`) once per map
into per-slot and per-pair arrays.
"""

from __future__ import annotations

import numpy as np

from depp_envs.battle.data.maps import BattleLayout
from depp_envs.battle.data.units import (
    AIR,
    CLIFF_WALKER,
    EFFECT_HEAL,
    EFFECT_LINE,
    EFFECT_SPLASH,
    ENEMY_SPEED_OVERRIDES,
    GROUND,
    OFF_CREEP_DECAY_PER_TICK,
    STRUCTURE,
    TICKS_PER_SECOND,
    UNIT_TABLE,
    ZERG,
)
from depp_envs.battle.engine import kernels
from depp_envs.battle.engine.kernels import (
    ATTACK,
    ATTACK_MOVE,
    BATTLE_STATE,
    ENEMY_AI_ATTACK_COLOSSI,
    ENEMY_AI_NONE,
    ENEMY_AI_STANDARD,
    HEAL,
    IDLE,
    MOVE,
    PAIR_CONSTANTS,
    SLOT_CONSTANTS,
    TICK_SETTINGS,
    UNIT_STATE,
)
from depp_envs.core import threads

__all__ = ["ATTACK", "ATTACK_MOVE", "HEAL", "IDLE", "MOVE", "THREADED_MIN_UNITS", "BattleSim"]

_NO_HIT = -(10**9)  # "no last hit" tick
#: a batch is cut into blocks of battles run by several threads (depp_envs.core.threads) from this
#: many units in all (battles x units per battle) on: below it the hand-off costs more than it saves
THREADED_MIN_UNITS = 4096
#: the unit state that the battles run phase by phase together may span (an L1 data cache holds it)
PASS_BYTES = 16 * 1024


class BattleSim:
    """B battles of one :class:`~depp_envs.battle.data.maps.BattleLayout`, as numpy arrays.

    Args:
        layout: the compiled map or scenario.
        num_envs: number of battles B.
        cooldown_jitter: add SC2's random weapon delay U[-1, +2] ticks per shot (§3.5 T4).
        spawn_jitter: half-width of the uniform spawn offset per coordinate (§2.4 S5).

    Public state (read after any tick; the kernels change these arrays in place, so they are never
    rebound): ``x``, ``y``, ``hp``, ``shield``, ``energy``, ``cooldown``, ``last_hit``, ``alive``,
    ``order_kind``, ``order_target``, ``goal_x``, ``goal_y``, ``attack_count``, ``pending_burst``,
    ``tick_count`` (per battle), ``fired_target`` (the last target each unit fired at in the
    current agent step, -1 if none; for rendering).
    """

    def __init__(self, layout: BattleLayout, num_envs: int, *, cooldown_jitter: bool = True, spawn_jitter: float = 0.1) -> None:
        self.layout = layout
        self.terrain = layout.terrain
        self.num_envs = B = int(num_envs)
        self.n_agents = nA = layout.n_agents
        self.n_enemies = layout.n_enemies
        self.n_units = U = layout.n_units
        self.cooldown_jitter = bool(cooldown_jitter)
        self.spawn_jitter = float(spawn_jitter)
        T = UNIT_TABLE
        t = layout.type_ids
        self.type_ids = t
        # ---- per-slot constants (U,)
        self.radius = T.radius[t].copy()
        speed = T.speed[t].copy()
        for name, value in ENEMY_SPEED_OVERRIDES.items():
            speed[(t == T.id_of(name)) & layout.is_enemy] = value
        self.speed = speed
        self.step_length = speed / TICKS_PER_SECOND
        self.mobility = T.mobility[t].copy()
        self.mobile = (self.mobility != STRUCTURE) & (speed > 0)
        self.hp_max = T.hp[t].copy()
        self.shield_max = T.shield[t].copy()
        self.armor = T.armor[t].copy()
        self.energy_max = T.energy_max[t].copy()
        self.cooldown_period = T.cooldown[t].copy()
        self.hits = T.hits[t].copy()
        self.effect = T.effect[t].copy()
        self.reach_base = T.weapon_range[t] + self.radius
        self.acquire_base = T.acquire_range[t] + self.radius
        self.has_shield = self.shield_max > 0
        self.zerg_regen = T.zerg_regen[t].copy()
        #: HP per tick a Zerg structure loses off creep (§3.4; no map has creep)
        self.decay = np.where((T.race[t] == ZERG) & T.structure[t], OFF_CREEP_DECAY_PER_TICK, 0.0)
        self.has_energy = self.energy_max > 0
        self.is_enemy = layout.is_enemy
        self.is_structure = self.mobility == STRUCTURE
        # ---- per-pair constants (U, U): [attacker, target]
        target_air = self.mobility == AIR
        self.can_target = (T.targets_ground[t][:, None] & ~target_air[None, :]) | (T.targets_air[t][:, None] & target_air[None, :])
        self.can_target &= self.is_enemy[:, None] != self.is_enemy[None, :]
        self.is_healer = self.effect == EFFECT_HEAL
        self.can_target &= ~self.is_healer[:, None]  # a healer's "weapon" never damages
        # heal_ok[a, t]: healer a may heal t (same side, Biological, not a healer, §3.3)
        self.heal_ok = (
            self.is_healer[:, None]
            & (self.is_enemy[:, None] == self.is_enemy[None, :])
            & T.biological[t][None, :]
            & ~self.is_healer[None, :]
        )
        self.heal_rate = np.where(self.is_healer, T.damage[t], 0.0) / TICKS_PER_SECOND
        self.raw_damage = (
            T.damage[t][:, None] + T.bonus_light[t][:, None] * T.light[t][None, :] + T.bonus_armored[t][:, None] * T.armored[t][None, :]
        )
        # collision pairs (§4.5): two ground units, ground and structure, two Colossi; never air
        ground_like = (self.mobility == GROUND) | (self.mobility == STRUCTURE)
        colossus = self.mobility == CLIFF_WALKER
        pair = (ground_like[:, None] & ground_like[None, :] & ~(self.is_structure[:, None] & self.is_structure[None, :])) | (
            colossus[:, None] & colossus[None, :]
        )
        np.fill_diagonal(pair, False)
        rsum = self.radius[:, None] + self.radius[None, :]
        weight = np.where(self.is_structure[None, :], 1.0, 0.5)
        weight = np.where(self.is_structure[:, None], 0.0, weight)
        ii, jj = np.meshgrid(np.arange(U), np.arange(U), indexing="ij")
        lo, hi = np.minimum(ii, jj), np.maximum(ii, jj)
        theta = 2.39996 * (U * lo + hi)
        sign = np.where(ii < jj, 1.0, -1.0)
        self.any_collision = bool(pair.any())
        limit = np.where(self.is_structure[nA:, None], self.reach_base[nA:, None], self.acquire_base[nA:, None]) + self.radius[None, :nA]
        self.acquire_limit2 = limit * limit  # (nE, nA)
        #: an enemy's order without a target (§5 E6): attack-move to the map's point, or stand
        self.default_enemy_kind = np.where(np.isnan(layout.amove_x), IDLE, ATTACK_MOVE).astype(np.int8)
        self.default_enemy_kind[:nA] = IDLE
        self._pairs = np.zeros(1, dtype=PAIR_CONSTANTS)
        #: the per-pair tables the kernels read (``sim.pairs["rsum2"][:U, :U]``; views into one record)
        self.pairs = self._pairs[0]
        tables = {
            "can_target": self.can_target,
            "heal_ok": self.heal_ok,
            "raw_damage": self.raw_damage,
            "rsum2": np.where(pair, rsum * rsum, -1.0),
            "rsum": rsum,
            "push_weight": np.where(pair, weight, 0.0),
            "degenerate_nx": sign * np.cos(theta),
            "degenerate_ny": sign * np.sin(theta),
        }
        for name, value in tables.items():
            self.pairs[name][:U, :U] = value
        self.pairs["acquire_limit2"][nA:U, :nA] = self.acquire_limit2
        self.has_heal = bool(self.is_healer.any())
        special = (self.effect == EFFECT_LINE) | (self.effect == EFFECT_SPLASH)
        self.slots = np.zeros(U, dtype=SLOT_CONSTANTS)
        slot_values = {
            "radius": self.radius,
            "step_length": self.step_length,
            "hp_max": self.hp_max,
            "shield_max": self.shield_max,
            "armor": self.armor,
            "energy_max": self.energy_max,
            "energy_rate": T.energy_regen[t] / TICKS_PER_SECOND,
            "cooldown_period": self.cooldown_period,
            "reach_base": self.reach_base,
            "heal_rate": self.heal_rate,
            "decay": self.decay,
            "mobility": self.mobility,
            "hits": self.hits,
            "effect": self.effect,
            "default_enemy_kind": self.default_enemy_kind,
            "mobile": self.mobile,
            "has_shield": self.has_shield,
            "zerg_regen": self.zerg_regen,
            "has_energy": self.has_energy,
            "is_enemy": self.is_enemy,
            "is_healer": self.is_healer,
            "splash_hittable": self.mobility != AIR,
        }
        for name, value in slot_values.items():
            self.slots[name] = value
        if not layout.enemy_ai:
            enemy_ai = ENEMY_AI_NONE
        elif layout.enemy_order_kind == "attack_colossi":
            enemy_ai = ENEMY_AI_ATTACK_COLOSSI
        else:
            enemy_ai = ENEMY_AI_STANDARD
        self.settings = np.zeros(1, dtype=TICK_SETTINGS)
        settings = {
            "n_agents": nA,
            "enemy_ai": enemy_ai,
            "enemy_healers": bool(self.is_healer[nA:].any()),
            "any_collision": self.any_collision,
            "cooldown_jitter": self.cooldown_jitter,
            "path_planning": self.terrain.path_planning,
            "any_shield": bool(self.has_shield.any()),
            "any_zerg_regen": bool(self.zerg_regen.any()),
            "any_energy": bool(self.has_energy.any()),
            "any_decay": bool((self.decay > 0).any()),
            "battles_per_pass": max(1, PASS_BYTES // (U * UNIT_STATE.itemsize)),
        }
        for name, value in settings.items():
            self.settings[name] = value
        #: the phase switches of ``kernels.run_ticks`` (the optional phases this map has)
        self.phases = kernels.switches(healing=self.has_heal, colossi=enemy_ai == ENEMY_AI_ATTACK_COLOSSI, special=bool(special.any()))
        self.world = self.terrain.world_tables()
        # at most 2 hits per shot; a line or splash shot (or a burst) hits up to every unit
        self._max_hits = 2 * U * (U if "special" in self.phases else 1)
        self._scratch = [kernels.make_scratch(self._max_hits)]
        # ---- dynamic state: (B, U) records; the public arrays are views of their fields
        self.units = np.zeros((B, U), dtype=UNIT_STATE)
        self.battles = np.zeros(B, dtype=BATTLE_STATE)
        for name in UNIT_STATE.names:
            setattr(self, name, self.units[name])
        self.tick_count = self.battles["tick_count"]
        self.episode_key = self.battles["episode_key"]
        self.last_hit[...] = _NO_HIT
        self.fired_target[...] = -1

    # ------------------------------------------------------------------ reset
    @property
    def reset_draws(self) -> int:
        """Uniforms drawn per battle at each reset (§8.2): spawn jitter (U x 2), map parameters, key (2)."""
        return 2 * self.n_units + self.layout.random_params + 2

    def reset(self, copies: np.ndarray, uniforms: np.ndarray) -> None:
        """Start new battles in ``copies`` from their ``[len(copies), reset_draws]`` uniforms."""
        lay = self.layout
        U = self.n_units
        c = copies
        n = len(c)
        jitter = (2.0 * uniforms[:, : 2 * U].reshape(n, U, 2) - 1.0) * self.spawn_jitter
        bx = np.broadcast_to(lay.base_x, (n, U))
        by = np.broadcast_to(lay.base_y, (n, U))
        jx = bx + jitter[:, :, 0] * lay.jitter_allowed
        jy = by + jitter[:, :, 1] * lay.jitter_allowed
        ok = np.ones((n, U), dtype=bool)
        for m in set(self.mobility.tolist()):
            sel = self.mobility == m
            ok[:, sel] = self.terrain.traversable(m, jx[:, sel], jy[:, sel])
        self.x[c] = np.where(ok, jx, bx)
        self.y[c] = np.where(ok, jy, by)
        self.hp[c] = self.hp_max
        self.shield[c] = self.shield_max
        self.energy[c] = np.where(self.has_energy, np.array([UNIT_TABLE.energy_start[t] for t in self.type_ids]), 0.0)
        self.cooldown[c] = 0.0
        self.last_hit[c] = _NO_HIT
        self.alive[c] = True
        kind = np.zeros(U, dtype=np.int8)
        goal_x = np.where(np.isnan(lay.amove_x), 0.0, lay.amove_x)
        goal_y = np.where(np.isnan(lay.amove_y), 0.0, lay.amove_y)
        target = np.zeros(U, dtype=np.int64)
        if lay.enemy_ai:
            kind[self.n_agents :] = self.default_enemy_kind[self.n_agents :]
        for slot, order in lay.initial_orders.items():
            k, tgt, gx, gy = self._parse_order(slot, order)
            kind[slot], target[slot], goal_x[slot], goal_y[slot] = k, tgt, gx, gy
        self.order_kind[c] = kind
        self.order_target[c] = target
        self.goal_x[c] = goal_x
        self.goal_y[c] = goal_y
        if lay.random_params:  # 2m_vs_1z: the enemy attack point is point + u * span, u drawn per reset
            u = uniforms[:, 2 * U : 2 * U + 1]
            self.goal_x[c, self.n_agents :] = goal_x[self.n_agents :] + u * lay.random_span[0]
            self.goal_y[c, self.n_agents :] = goal_y[self.n_agents :] + u * lay.random_span[1]
        self.attack_count[c] = 0
        self.fired_target[c] = -1
        self.pending_burst[c] = False
        self.tick_count[c] = 0
        key_u = uniforms[:, -2:]
        hi = np.floor(key_u[:, 0] * 4294967296.0).astype(np.uint64)
        lo = np.floor(key_u[:, 1] * 4294967296.0).astype(np.uint64)
        self.episode_key[c] = (hi << np.uint64(32)) | lo

    def _parse_order(self, slot: int, order: tuple) -> tuple[int, int, float, float]:
        kind = order[0]
        if kind == "stop":
            return IDLE, 0, 0.0, 0.0
        if kind == "move":
            return MOVE, 0, float(order[1][0]), float(order[1][1])
        if kind == "attack":
            target = int(order[1])
            if not (0 <= target < self.n_units) or not self.can_target[slot, target]:
                raise ValueError(f"order of slot {slot}: cannot attack slot {target}")
            return ATTACK, target, 0.0, 0.0
        if kind == "attack_move":
            return ATTACK_MOVE, 0, float(order[1][0]), float(order[1][1])
        if kind == "heal":
            target = int(order[1])
            if not (0 <= target < self.n_units) or not self.heal_ok[slot, target]:
                raise ValueError(f"order of slot {slot}: cannot heal slot {target}")
            return HEAL, target, 0.0, 0.0
        raise ValueError(f"order of slot {slot}: kind must be 'attack', 'heal', 'move', 'attack_move' or 'stop', got {kind!r}")

    # ------------------------------------------------------------------ agent orders
    def issue_actions(self, actions: np.ndarray, move_amount: float) -> None:
        """Turn SMAC actions ``[B, n_agents]`` into ally orders (docs/reference/battle.md §7.2)."""
        nA = self.n_agents
        a = actions
        kind = self.order_kind[:, :nA]
        alive = self.alive[:, :nA]
        self.fired_target[:] = -1
        stop = (a == 1) & alive
        kind[stop] = IDLE
        move = (a >= 2) & (a <= 5) & alive
        if move.any():
            b, i = np.nonzero(move)
            d = a[b, i]
            m = float(move_amount)
            dx = np.select([d == 4, d == 5], [m, -m], 0.0)
            dy = np.select([d == 2, d == 3], [m, -m], 0.0)
            self.goal_x[b, i] = self.x[b, i] + dx
            self.goal_y[b, i] = self.y[b, i] + dy
            kind[b, i] = MOVE
        attack = (a >= 6) & alive
        if self.has_heal:  # a healer's action 6 + j heals ally j (§7.2)
            heal = attack & self.is_healer[None, :nA]
            if heal.any():
                b, i = np.nonzero(heal)
                t = a[b, i] - 6
                ok = t < nA
                ok[ok] = self.heal_ok[i[ok], t[ok]]
                kind[b[ok], i[ok]] = HEAL
                self.order_target[b[ok], i[ok]] = t[ok]
                attack &= ~heal
        if attack.any():
            b, i = np.nonzero(attack)
            t = nA + a[b, i] - 6
            ok = self.can_target[i, t]  # SC2 rejects an attack on a target the weapon cannot hit
            kind[b[ok], i[ok]] = ATTACK
            self.order_target[b[ok], i[ok]] = t[ok]

    # ------------------------------------------------------------------ ticks
    def ticks(self, n: int) -> None:
        """Advance every battle by ``n`` ticks (phases P1-P8 of docs/reference/battle.md §6 each).

        The one place that decides how a batch runs: one compiled call over all battles, or, from
        :data:`THREADED_MIN_UNITS` units on, contiguous blocks of battles on several threads
        (:mod:`depp_envs.core.threads`); battles are independent, so the result is the same bit for bit.
        """
        B = self.num_envs
        blocks = self.thread_blocks()
        while len(self._scratch) < blocks:
            self._scratch.append(kernels.make_scratch(self._max_hits))
        args = (int(n), self.units, self.battles, self.slots, self._pairs, self.world, self.settings)
        if blocks == 1:
            kernels.run_ticks(*args, *self._scratch[0], 0, B, **self.phases)
            return
        block_of = {B * k // blocks: k for k in range(blocks)}  # the first battle of each block
        threads.run_in_blocks(
            lambda first, last: kernels.run_ticks(*args, *self._scratch[block_of[first]], first, last, **self.phases), B, blocks
        )

    def thread_blocks(self) -> int:
        """Blocks of battles :meth:`ticks` runs on separate threads (1: one call over the whole batch)."""
        return threads.blocks_for_units(self.num_envs, self.n_units, THREADED_MIN_UNITS)

    def tick(self) -> None:
        """Advance every battle by one tick."""
        self.ticks(1)

    def apply_hits(self, battles: np.ndarray, targets: np.ndarray, raws: np.ndarray) -> None:
        """Apply hits (battle, target slot, raw damage), given in emission order, as the damage phase
        does (docs/reference/battle.md §3.2 D2-D6): per battle, grouped by target, shields first."""
        battles, targets, raws = np.asarray(battles), np.asarray(targets, dtype=np.int64), np.asarray(raws, dtype=np.float64)
        for b in np.unique(battles):
            sel = battles == b
            kernels.apply_hits_of_battle(self.units, self.battles, self.slots, int(b), targets[sel], raws[sel], *self._scratch[0])

    # ------------------------------------------------------------------ views
    @property
    def positions(self) -> np.ndarray:
        """``(B, U, 2)`` unit positions (a copy)."""
        return np.stack([self.x, self.y], axis=-1)
