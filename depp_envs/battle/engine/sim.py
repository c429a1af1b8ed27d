"""The batched battle engine: B independent battles of one map, stepped tick by tick (docs/reference/battle.md §3-§6).

State is a struct of arrays of shape ``(B, U)`` (allies first, then enemies; slots never move, dead
units stay in place with ``alive`` False). One tick (1/16 game second) runs the phases of §6 for all
battles and units at once:

- P1 enemy AI (:mod:`depp_envs.battle.engine.enemy_ai`),
- P2 intent and P3 movement with wall sliding (§4.4),
- P4 soft push-apart collision (§4.5),
- P5 weapons: cooldowns and firing from the post-movement positions (§3.5),
- P6 damage resolution, shields before armor, in the canonical hit order (§3.2),
- P7 deaths, P8 regeneration (§3.4).

The only Python loops are over the ticks of a step (in the env), over mobility classes and over
the (at most one) enemy Medivac of a map (§5 E10); every phase is vectorised over battles and
units. Special weapons (§3.3): Colossus line splash, Baneling explosions and death bursts, Medivac
healing; walled maps steer along the path tables of :mod:`depp_envs.battle.world.pathing`. Per-type data are gathered from the unit table
(:mod:`depp_envs.battle.data.units`) once per map into per-slot arrays.

With ``kernel="auto"`` or ``"numba"`` (the default) the enemy AI, ground movement on rectangular
maps, the collision pairs and single-target weapons run as the compiled loops of
:mod:`depp_envs.battle.engine.compiled` instead, with bitwise identical results.
"""

from __future__ import annotations

import numpy as np

from depp_envs.battle.data.maps import BattleLayout
from depp_envs.battle.data.units import (
    AIR,
    CLIFF_WALKER,
    EFFECT_HEAL,
    EFFECT_LINE,
    EFFECT_SINGLE,
    EFFECT_SPLASH,
    ENEMY_SPEED_OVERRIDES,
    GROUND,
    SHIELD_REGEN_DELAY_TICKS,
    SHIELD_REGEN_PER_TICK,
    STRUCTURE,
    TICKS_PER_SECOND,
    UNIT_TABLE,
    ZERG_REGEN_PER_TICK,
)
from depp_envs.battle.engine import compiled, enemy_ai
from depp_envs.battle.world.terrain import MAP_SIZE
from depp_envs.core.checks import check_choice

#: engine kernels: "auto" (= "numba", depp_envs.battle.engine.compiled), "numba", "numpy"
KERNELS = ("auto", "numba", "numpy")


def resolve_kernel(kernel: str) -> str:
    """The kernel that runs for a ``kernel`` setting: ``"numba"`` or ``"numpy"``."""
    kernel = check_choice("battle", "kernel", kernel, KERNELS)
    return "numba" if kernel == "auto" else kernel


# order kinds (docs/reference/battle.md §4.1)
IDLE, MOVE, ATTACK, HEAL, ATTACK_MOVE = 0, 1, 2, 3, 4

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_NO_HIT = -(10**9)  # "no last hit" tick
# special weapons (docs/reference/battle.md §3.3)
LINE_HALF_LENGTH, LINE_HALF_WIDTH = 0.15, 1.4  # Colossus: rectangle along / across the attack line
SPLASH_RADIUS = 2.2  # Baneling: centre-to-edge radius of the explosion


def splitmix_uniform(key: np.ndarray, slot: np.ndarray, counter: np.ndarray) -> np.ndarray:
    """Counter-based uniforms in [0, 1) (docs/reference/battle.md §8.2): SplitMix64 of key + golden * (2^32 slot + counter + 1)."""
    with np.errstate(over="ignore"):
        z = key.astype(np.uint64) + _GOLDEN * ((slot.astype(np.uint64) << np.uint64(32)) + counter.astype(np.uint64) + np.uint64(1))
        z = (z ^ (z >> np.uint64(30))) * _MIX1
        z = (z ^ (z >> np.uint64(27))) * _MIX2
        z = z ^ (z >> np.uint64(31))
    return (z >> np.uint64(11)).astype(np.float64) * (1.0 / 9007199254740992.0)


class BattleSim:
    """B battles of one :class:`~depp_envs.battle.data.maps.BattleLayout`, as numpy arrays.

    Args:
        layout: the compiled map or scenario.
        num_envs: number of battles B.
        cooldown_jitter: add SC2's random weapon delay U[-1, +2] ticks per shot (§3.5 T4).
        spawn_jitter: half-width of the uniform spawn offset per coordinate (§2.4 S5).
        kernel: ``"auto"`` (= ``"numba"``, the compiled kernels of :mod:`depp_envs.battle.engine.compiled`)
            or ``"numpy"``; both give identical trajectories.
            Settable between ticks through the ``kernel`` attribute.

    Public state (read after any tick): ``x``, ``y``, ``hp``, ``shield``, ``energy``, ``cooldown``,
    ``last_hit``, ``alive``, ``order_kind``, ``order_target``, ``goal_x``, ``goal_y``, ``attack_count``,
    ``tick_count`` (per battle), ``fired_target`` (the last target each unit fired at in the
    current agent step, -1 if none; for rendering).
    """

    def __init__(
        self, layout: BattleLayout, num_envs: int, *, cooldown_jitter: bool = True, spawn_jitter: float = 0.1, kernel: str = "auto"
    ) -> None:
        self.kernel = kernel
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
        self.has_energy = self.energy_max > 0
        # per-map constants of P8, so a tick does not re-reduce them
        self._any_shield, self._any_zerg_regen = bool(self.has_shield.any()), bool(self.zerg_regen.any())
        self._any_energy = bool(self.has_energy.any())
        self._energy_rate = T.energy_regen[t] / TICKS_PER_SECOND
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
        self._raw_flat = self.raw_damage.ravel()
        self._can_target_flat = self.can_target.ravel()
        # collision pairs (§4.5): two ground units, ground and structure, two Colossi; never air
        ground_like = (self.mobility == GROUND) | (self.mobility == STRUCTURE)
        colossus = self.mobility == CLIFF_WALKER
        pair = (ground_like[:, None] & ground_like[None, :] & ~(self.is_structure[:, None] & self.is_structure[None, :])) | (
            colossus[:, None] & colossus[None, :]
        )
        np.fill_diagonal(pair, False)
        rsum = self.radius[:, None] + self.radius[None, :]
        self._rsum = rsum
        self._rsum2 = np.where(pair, rsum * rsum, -1.0)
        # float32 candidate test with a margin far above float32 rounding of coordinates below 32
        self._candidate_r2 = np.where(pair, (rsum + 1e-3) ** 2, -1.0).astype(np.float32)
        self._pair_dx: np.ndarray | None = None
        self._pair_dy: np.ndarray | None = None
        self._pair_hit: np.ndarray | None = None
        self._disp_x: np.ndarray | None = None
        self._disp_y: np.ndarray | None = None
        weight = np.where(self.is_structure[None, :], 1.0, 0.5)
        weight = np.where(self.is_structure[:, None], 0.0, weight)
        self._push_weight = np.where(pair, weight, 0.0)
        ii, jj = np.meshgrid(np.arange(U), np.arange(U), indexing="ij")
        lo, hi = np.minimum(ii, jj), np.maximum(ii, jj)
        theta = 2.39996 * (U * lo + hi)
        sign = np.where(ii < jj, 1.0, -1.0)
        self._degenerate_nx = sign * np.cos(theta)
        self._degenerate_ny = sign * np.sin(theta)
        self.any_collision = bool(pair.any())
        self._mobility_classes = sorted({int(m) for m in self.mobility[self.mobile]})
        ground_rect = self.terrain.rects[GROUND]
        #: (cx0, cx1 + 1, cy0, cy1 + 1) of the walkable rectangle when every mobile unit is a ground
        #: unit on a rectangle of cells (the compiled movement kernel's case), else None
        self._move_rect = (
            np.array([ground_rect[0], ground_rect[1] + 1, ground_rect[2], ground_rect[3] + 1], dtype=np.float64)
            if ground_rect is not None and self._mobility_classes == [GROUND]
            else None
        )
        self._far = 1.0e6 + 10.0 * np.arange(U)  # dead units are parked far apart for the collision test
        self.enemy_slots = np.arange(nA, U)
        limit = np.where(self.is_structure[nA:, None], self.reach_base[nA:, None], self.acquire_base[nA:, None]) + self.radius[None, :nA]
        self.acquire_limit2 = limit * limit  # (nE, nA)
        self.max_acquire_limit2 = self.acquire_limit2.max(axis=1) if nA else np.zeros(U - nA)
        self.default_enemy_kind = np.where(np.isnan(layout.amove_x[nA:]), IDLE, ATTACK_MOVE).astype(np.int8)
        # ---- dynamic state (B, U)
        self._row_offset = (np.arange(B) * U)[:, None]
        self.x = np.zeros((B, U))
        self.y = np.zeros((B, U))
        self.hp = np.zeros((B, U))
        self.shield = np.zeros((B, U))
        self.energy = np.zeros((B, U))
        self.cooldown = np.zeros((B, U))
        self.last_hit = np.full((B, U), _NO_HIT, dtype=np.int64)
        self.alive = np.zeros((B, U), dtype=bool)
        self.order_kind = np.zeros((B, U), dtype=np.int8)
        self.order_target = np.zeros((B, U), dtype=np.int64)
        self.goal_x = np.zeros((B, U))
        self.goal_y = np.zeros((B, U))
        self.attack_count = np.zeros((B, U), dtype=np.int64)
        self.fired_target = np.full((B, U), -1, dtype=np.int64)
        self.tick_count = np.zeros(B, dtype=np.int64)
        self.episode_key = np.zeros(B, dtype=np.uint64)
        self._has_heal = bool(np.any(self.effect == 3))
        self._special = bool(np.any((self.effect == EFFECT_LINE) | (self.effect == EFFECT_SPLASH)))
        self._splash_hittable = self.mobility != AIR  # line and splash hit ground, cliff-walker, structure
        self._is_splash = self.effect == EFFECT_SPLASH
        #: Baneling death bursts scheduled for the next tick's damage phase (§3.3, §6 P7)
        self.pending_burst = np.zeros((B, U), dtype=bool)
        self._exploded = np.zeros((B, U), dtype=bool)

    # ------------------------------------------------------------------ kernel
    @property
    def kernel(self) -> str:
        """The kernel setting (``"auto"``, ``"numba"`` or ``"numpy"``); see :attr:`active_kernel`."""
        return self._kernel

    @kernel.setter
    def kernel(self, value: str) -> None:
        self._use_numba = resolve_kernel(value) == "numba"
        self._kernel = value

    @property
    def active_kernel(self) -> str:
        """The kernel the next tick runs: ``"numba"`` or ``"numpy"``."""
        return "numba" if self._use_numba else "numpy"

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
            kind[self.n_agents :] = self.default_enemy_kind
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
        self._exploded[c] = False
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
        if self._has_heal:  # a healer's action 6 + j heals ally j (§7.2)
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
        """Advance every battle by ``n`` ticks: :meth:`tick` ``n`` times, or one compiled call doing the same.

        The compiled call (:func:`depp_envs.battle.engine.compiled.ticks`) covers what runs through the
        compiled phase kernels anyway on small batches: rectangular maps without healers, Banelings,
        Colossi or the ``attack_colossi`` enemy order, below the threading threshold.
        """
        if not self._fused_ticks():
            for _ in range(n):
                self.tick()
            return
        if self._disp_x is None:
            self._disp_x = np.empty((self.num_envs, self.n_units))
            self._disp_y = np.empty((self.num_envs, self.n_units))
        enemy = (
            bool(self.layout.enemy_ai),
            *(self.x, self.y, self.alive, self.order_kind, self.order_target, self.n_agents, self.can_target),
            *(self.reach_base, self.radius, self.mobile, self.acquire_limit2, self.default_enemy_kind),
        )
        move = (
            *(self.x, self.y, self.alive, self.order_kind, self.order_target, self.goal_x, self.goal_y),
            *(self.mobile, self.reach_base, self.radius, self.step_length, self._move_rect, False),
        )
        collision = (
            *(self.x, self.y, self.alive, self._candidate_r2, self._rsum2, self._rsum, self._push_weight),
            *(self._degenerate_nx, self._degenerate_ny, self._disp_x, self._disp_y, self._move_rect, True),
        )
        weapons = (
            *(self.x, self.y, self.alive, self.order_kind, self.order_target, self.cooldown, self.attack_count),
            *(self.fired_target, self.hp, self.shield, self.last_hit, self.tick_count, self.episode_key, self.reach_base),
            *(self.radius, self.cooldown_period, self.hits, self.raw_damage, self.armor, bool(self.cooldown_jitter)),
        )
        regen = (
            *(self.alive, self.hp, self.shield, self.order_kind, self.order_target, self.energy, self.last_hit, self.tick_count),
            *(self.has_shield, self.shield_max, self.zerg_regen, self.hp_max, self.has_energy, self._energy_rate, self.energy_max),
            *(self._any_shield, self._any_zerg_regen, self._any_energy),
            *(SHIELD_REGEN_DELAY_TICKS, SHIELD_REGEN_PER_TICK, ZERG_REGEN_PER_TICK),
        )
        compiled.ticks(int(n), enemy, move, bool(self.any_collision), collision, weapons, regen, self.tick_count)

    def _fused_ticks(self) -> bool:
        return (
            self._use_numba
            and self._move_rect is not None
            and not self._special
            and not self._has_heal
            and (not self.layout.enemy_ai or self.layout.enemy_order_kind != "attack_colossi")
            and self.num_envs * self.n_units < compiled.THREADED_MIN_UNITS
        )

    def tick(self) -> None:
        """Advance every battle by one tick (phases P1-P8 of docs/reference/battle.md §6)."""
        if self.layout.enemy_ai:
            enemy_ai.update_enemy_orders(self)  # P1
        self._move()  # P2, P3
        if self.any_collision:
            self._collide()  # P4
        self._weapons()  # P5, P6
        if self._has_heal:
            self._heal()  # P6: heals after the damage
        self._deaths()  # P7
        self._regenerate()  # P8
        self.tick_count += 1

    def target_positions(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(tx, ty, flat index)`` of every unit's order target (meaningful where it attacks)."""
        flat = self._row_offset + self.order_target
        return self.x.ravel()[flat], self.y.ravel()[flat], flat

    def _move(self) -> None:
        if self._use_numba and self._move_rect is not None:
            compiled.move_rect(
                self.x,
                self.y,
                self.alive,
                self.order_kind,
                self.order_target,
                self.goal_x,
                self.goal_y,
                self.mobile,
                self.reach_base,
                self.radius,
                self.step_length,
                self._move_rect,
                self._has_heal,
            )
            return
        kind = self.order_kind
        alive = self.alive
        x, y = self.x, self.y
        has_target = ((kind == ATTACK) | (kind == HEAL)) & alive if self._has_heal else (kind == ATTACK) & alive
        tx, ty, _ = self.target_positions()
        reach = self.reach_base + self.radius[self.order_target]
        dx, dy = tx - x, ty - y
        in_reach = has_target & (dx * dx + dy * dy <= reach * reach)
        goal_kind = (kind == MOVE) | (kind == ATTACK_MOVE)
        moving = alive & self.mobile & ((has_target & ~in_reach) | goal_kind)
        if not moving.any():
            return
        gx = np.where(has_target, tx, self.goal_x)
        gy = np.where(has_target, ty, self.goal_y)
        nx, ny = x.copy(), y.copy()
        for m in self._mobility_classes:
            cls = (self.mobility == m)[None, :] & moving
            if not cls.any():
                continue
            qx, qy, ax, ay = self.terrain.resolve_goals(m, x, y, gx, gy)
            vx, vy = ax - x, ay - y
            dist = np.sqrt(vx * vx + vy * vy)
            step = self.step_length
            scale = (step / np.maximum(dist, 1e-9)) * (dist > 1e-9)
            px = x + vx * scale
            py = y + vy * scale
            arrive = cls & goal_kind & (ax == qx) & (ay == qy) & (dist <= step)
            px = np.where(arrive, qx, px)
            py = np.where(arrive, qy, py)
            nx = np.where(cls, px, nx)
            ny = np.where(cls, py, ny)
            done = arrive & (kind == MOVE)
            if done.any():
                kind[done] = IDLE
        self._apply_terrain(x, y, nx, ny)

    def _apply_terrain(self, x: np.ndarray, y: np.ndarray, nx: np.ndarray, ny: np.ndarray) -> None:
        """§4.4 step 5: keep the new point if traversable, else slide along x, then y, else stay."""
        if self._mobility_classes == [GROUND] or not self._mobility_classes:
            mob: int | np.ndarray = GROUND
        else:
            mob = self.mobility[None, :]
        ok = self.terrain.traversable(mob, nx, ny)
        if ok.all():
            self.x[...] = nx
            self.y[...] = ny
            return
        ok_x = self.terrain.traversable(mob, nx, y)
        ok_y = self.terrain.traversable(mob, x, ny)
        self.x[...] = np.where(ok | ok_x, nx, x)
        self.y[...] = np.where(ok, ny, np.where(ok_x, y, np.where(ok_y, ny, y)))
        if AIR in self._mobility_classes:  # air units: clamped to the map square
            air = self.mobility == AIR
            self.x[:, air] = np.clip(nx[:, air], 0.0, MAP_SIZE - 1e-6)
            self.y[:, air] = np.clip(ny[:, air], 0.0, MAP_SIZE - 1e-6)

    def _collide(self) -> None:
        """§4.5: one Jacobi push-apart pass over all overlapping colliding pairs.

        Candidate pairs come from a float32 all-pairs test with a 1e-3 margin (unit-major buffers,
        4 bytes per pair); the exact overlap test and the displacements are then computed in
        float64 on the candidates only, so the float32 pass never changes the result.
        """
        B, U = self.num_envs, self.n_units
        if self._use_numba:
            self._collide_compiled()
            return
        candidates = self._candidates_dense()
        if candidates is None:
            return
        b, i, j, pair = candidates
        xf, yf = self.x.ravel(), self.y.ravel()
        ui, uj = b * U + i, b * U + j
        ddx = xf[ui] - xf[uj]
        ddy = yf[ui] - yf[uj]
        d2 = ddx * ddx + ddy * ddy
        exact = d2 < self._rsum2.ravel()[pair]
        if not exact.all():
            pair, ui, ddx, ddy, d2 = pair[exact], ui[exact], ddx[exact], ddy[exact], d2[exact]
            if pair.size == 0:
                return
        dist = np.sqrt(d2)
        amount = self._push_weight.ravel()[pair] * (self._rsum.ravel()[pair] - dist)
        small = dist < 1e-9
        if small.any():
            safe = np.where(small, 1.0, dist)
            nx = np.where(small, self._degenerate_nx.ravel()[pair], ddx / safe)
            ny = np.where(small, self._degenerate_ny.ravel()[pair], ddy / safe)
        else:
            nx, ny = ddx / dist, ddy / dist
        disp_x = np.bincount(ui, weights=amount * nx, minlength=B * U).reshape(B, U)
        disp_y = np.bincount(ui, weights=amount * ny, minlength=B * U).reshape(B, U)
        x, y = self.x.copy(), self.y.copy()
        self._apply_terrain(x, y, x + disp_x, y + disp_y)

    def _collide_compiled(self) -> None:
        """§4.5 with the compiled pair loop (same candidates, values and summation order as above)."""
        if self._disp_x is None:
            self._disp_x = np.empty((self.num_envs, self.n_units))
            self._disp_y = np.empty((self.num_envs, self.n_units))
        disp_x, disp_y = self._disp_x, self._disp_y
        n = compiled.collision_displacements(
            self.x,
            self.y,
            self.alive,
            self._candidate_r2,
            self._rsum2,
            self._rsum,
            self._push_weight,
            self._degenerate_nx,
            self._degenerate_ny,
            disp_x,
            disp_y,
            self._move_rect if self._move_rect is not None else np.zeros(4),
            self._move_rect is not None,
        )
        if n == 0 or self._move_rect is not None:
            return
        x, y = self.x.copy(), self.y.copy()
        self._apply_terrain(x, y, x + disp_x, y + disp_y)

    def _candidates_dense(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
        """Candidate pairs from a float32 all-pairs test in unit-major (U, U, B) buffers (small U)."""
        B, U = self.num_envs, self.n_units
        if self._pair_dx is None:
            self._pair_dx = np.empty((U, U, B), dtype=np.float32)
            self._pair_dy = np.empty((U, U, B), dtype=np.float32)
            self._pair_hit = np.empty((U, U, B), dtype=bool)
        alive = self.alive
        cx = np.ascontiguousarray(np.where(alive, self.x - 16.0, self._far).T, dtype=np.float32)
        cy = np.ascontiguousarray(np.where(alive, self.y - 16.0, self._far).T, dtype=np.float32)
        bx, by, hit = self._pair_dx, self._pair_dy, self._pair_hit
        np.subtract(cx[:, None, :], cx[None, :, :], out=bx)
        np.multiply(bx, bx, out=bx)
        np.subtract(cy[:, None, :], cy[None, :, :], out=by)
        np.multiply(by, by, out=by)
        np.add(bx, by, out=bx)
        np.less(bx, self._candidate_r2[:, :, None], out=hit)
        idx = np.flatnonzero(hit)  # ordered by (i, j, b): for each unit, its partners j ascending
        if idx.size == 0:
            return None
        pair = idx // B
        b = idx - pair * B
        i = pair // U
        return b, i, pair - i * U, pair

    def _weapons(self) -> None:
        """P5 and P6: cooldowns, firing from the post-movement positions, damage resolution."""
        if self._use_numba and not self._special:
            compiled.weapons_single(
                self.x,
                self.y,
                self.alive,
                self.order_kind,
                self.order_target,
                self.cooldown,
                self.attack_count,
                self.fired_target,
                self.hp,
                self.shield,
                self.last_hit,
                self.tick_count,
                self.episode_key,
                self.reach_base,
                self.radius,
                self.cooldown_period,
                self.hits,
                self.raw_damage,
                self.armor,
                self.cooldown_jitter,
            )
            return
        alive = self.alive
        kind = self.order_kind
        cd = self.cooldown
        cd -= alive
        has_target = (kind == ATTACK) & alive
        bursts = self.pending_burst.any() if self._special else False
        if not has_target.any() and not bursts:
            return
        tx, ty, _ = self.target_positions()
        reach = self.reach_base + self.radius[self.order_target]
        dx, dy = tx - self.x, ty - self.y
        fire = has_target & (cd <= 1e-6) & (dx * dx + dy * dy <= reach * reach)
        if not fire.any() and not bursts:
            return
        fb, fa = np.nonzero(fire)
        ft = self.order_target[fb, fa]
        c = cd[fb, fa]
        period = np.where(c > -1.0, c, 0.0) + self.cooldown_period[fa]
        if self.cooldown_jitter:
            period += -1.0 + 3.0 * splitmix_uniform(self.episode_key[fb], fa, self.attack_count[fb, fa])
        cd[fb, fa] = period
        self.attack_count[fb, fa] += 1
        self.fired_target[fb, fa] = ft
        if not self._special:
            raw = self._raw_flat[fa * self.n_units + ft]
            hits = self.hits[fa]
            if np.all(hits == 1):
                eb, et, er = fb, ft, raw
            else:
                rep = np.repeat(np.arange(fa.size), hits)  # hit 1 then hit 2 of each attacker, attackers by slot
                eb, et, er = fb[rep], ft[rep], raw[rep]
            self.apply_hits(eb, et, er)
            return
        self._special_hits(fb, fa, ft)

    def _special_hits(self, fb: np.ndarray, fa: np.ndarray, ft: np.ndarray) -> None:
        """§3.3 / D6 with line and splash weapons: pending Baneling bursts first (by slot), then each
        firing attacker's hits by slot, hit 1 before hit 2, each to its affected units in slot order."""
        U = self.n_units
        x, y, alive = self.x, self.y, self.alive
        pb, pa = np.nonzero(self.pending_burst)
        self.pending_burst[...] = False
        src_b = np.concatenate([pb, fb])
        src_a = np.concatenate([pa, fa])
        n_burst = pb.size
        # affected[k, u]: the units hit by source k (bursts, then firing attackers)
        ox, oy = x[src_b], y[src_b]  # (K, U) positions of all units of the source's battle
        enemy_of = self.is_enemy[src_a][:, None] != self.is_enemy[None, :]
        hittable = alive[src_b] & enemy_of & self._splash_hittable[None, :]
        sx = x[src_b, src_a][:, None]
        sy = y[src_b, src_a][:, None]
        affected = np.zeros((src_a.size, U), dtype=bool)
        effect = np.concatenate([np.full(n_burst, EFFECT_SPLASH), self.effect[fa]])
        splash = effect == EFFECT_SPLASH
        if splash.any():
            d2 = (ox[splash] - sx[splash]) ** 2 + (oy[splash] - sy[splash]) ** 2
            lim = SPLASH_RADIUS + self.radius[None, :]
            affected[splash] = hittable[splash] & (d2 <= lim * lim)
        line = effect == EFFECT_LINE
        if line.any():
            k = np.flatnonzero(line)
            tgt = ft[k - n_burst]
            txl, tyl = x[src_b[k], tgt][:, None], y[src_b[k], tgt][:, None]
            ux, uy = txl - sx[k], tyl - sy[k]
            norm = np.maximum(np.hypot(ux, uy), 1e-12)
            ux, uy = ux / norm, uy / norm
            rx, ry = ox[k] - txl, oy[k] - tyl
            du = np.maximum(np.abs(rx * ux + ry * uy) - LINE_HALF_LENGTH, 0.0)
            dv = np.maximum(np.abs(-rx * uy + ry * ux) - LINE_HALF_WIDTH, 0.0)
            r = self.radius[None, :]
            affected[k] = hittable[k] & (du * du + dv * dv <= r * r)
            affected[k, tgt] = True  # the primary target is always hit
        single = effect == EFFECT_SINGLE
        if single.any():
            k = np.flatnonzero(single)
            affected[k, ft[k - n_burst]] = True
        hits = np.concatenate([np.ones(n_burst, dtype=np.int64), self.hits[fa]])
        max_hits = int(hits.max()) if hits.size else 1
        sel = affected[:, None, :] & (np.arange(max_hits)[None, :, None] < hits[:, None, None])
        kk, _, uu = np.nonzero(sel)  # lexicographic: source, hit, unit
        if kk.size:
            self.apply_hits(src_b[kk], uu, self._raw_flat[src_a[kk] * U + uu])
        # Banelings that fired explode and die this tick (P7 counts the death; no second burst)
        exploded = np.zeros_like(self._exploded)
        boom = self._is_splash[fa]
        if boom.any():
            exploded[fb[boom], fa[boom]] = True
            self.hp[fb[boom], fa[boom]] = 0.0
            self.shield[fb[boom], fa[boom]] = 0.0
        self._exploded = exploded

    def apply_hits(self, eb: np.ndarray, et: np.ndarray, raw: np.ndarray) -> None:
        """§3.2 D2-D6: apply hits (battle, target slot, raw damage) given in canonical order.

        Shields absorb first (no armor); the HP part of each hit is reduced by the target's armor,
        with a minimum of 0.5 on unshielded hits. The shield left before each hit is the target's
        shield minus the raw damage of the earlier hits on it (a segmented prefix sum), which
        reproduces the sequential rule exactly.
        """
        U = self.n_units
        key = eb * U + et
        if key.size > 1:
            order = np.argsort(key, kind="stable")
            key, raw = key[order], raw[order]
            eb = eb[order]
        shield = self.shield.ravel()
        hp = self.hp.ravel()
        s0 = shield[key]
        if key.size > 1:
            first = np.empty(key.size, dtype=bool)
            first[0] = True
            np.not_equal(key[1:], key[:-1], out=first[1:])
            before = np.cumsum(raw) - raw
            start = np.maximum.accumulate(np.where(first, np.arange(key.size), 0))
            prefix = before - before[start]
            s_before = np.maximum(s0 - prefix, 0.0)
        else:
            s_before = s0
        armor = self.armor[key % U]
        hp_loss = np.where(
            s_before >= raw, 0.0, np.where(s_before > 0.0, np.maximum(raw - s_before - armor, 0.0), np.maximum(raw - armor, 0.5))
        )
        shield_loss = np.minimum(s_before, raw)
        np.subtract.at(hp, key, hp_loss)
        if np.any(shield_loss):
            np.subtract.at(shield, key, shield_loss)
        self.last_hit.ravel()[key] = self.tick_count[eb]

    def _heal(self) -> None:
        """§3.3: each healer with a heal order and its target in reach heals min(9/16, missing HP,
        3 energy) per tick and spends a third of it as energy; full-HP targets are held."""
        kind = self.order_kind
        on = (kind == HEAL) & self.alive
        if not on.any():
            return
        tx, ty, flat = self.target_positions()
        reach = self.reach_base + self.radius[self.order_target]
        dx, dy = tx - self.x, ty - self.y
        hp = self.hp.ravel()
        hpmax = self.hp_max[self.order_target]
        on &= (dx * dx + dy * dy <= reach * reach) & self.alive.ravel()[flat] & (hp[flat] > 0.0)
        if not on.any():
            return
        hb, ha = np.nonzero(on)
        ft = flat[hb, ha]
        amount = np.minimum(np.minimum(self.heal_rate[ha], hpmax[hb, ha] - hp[ft]), 3.0 * self.energy[hb, ha])
        amount = np.maximum(amount, 0.0)
        np.add.at(hp, ft, amount)
        hp[ft] = np.minimum(hp[ft], self.hp_max[ft % self.n_units])  # two healers on one target
        self.energy[hb, ha] -= amount / 3.0

    def _deaths(self) -> None:
        """P7: units at HP <= 0 die; orders on dead targets end."""
        alive = self.alive
        dead = alive & (self.hp <= 0.0)
        if not dead.any():
            return
        if self._special:  # a Baneling killed by damage bursts at its position next tick (§3.3)
            self.pending_burst |= dead & self._is_splash[None, :] & ~self._exploded
        alive &= ~dead
        self.hp[dead] = 0.0
        self.shield[dead] = 0.0
        _, _, flat = self.target_positions()
        lost = ((self.order_kind == ATTACK) | (self.order_kind == HEAL)) & ~alive.ravel()[flat]
        self.order_kind[lost] = IDLE

    def _regenerate(self) -> None:
        """P8: Protoss shields after 160 ticks without a hit, Zerg HP, Medivac energy."""
        alive = self.alive
        if self._any_shield:
            regen = alive & self.has_shield & ((self.tick_count[:, None] - self.last_hit) >= SHIELD_REGEN_DELAY_TICKS)
            regen &= self.shield < self.shield_max
            if regen.any():
                np.copyto(self.shield, np.minimum(self.shield + SHIELD_REGEN_PER_TICK, self.shield_max), where=regen)
        if self._any_zerg_regen:
            regen = alive & self.zerg_regen
            np.copyto(self.hp, np.minimum(self.hp + ZERG_REGEN_PER_TICK, self.hp_max), where=regen)
        if self._any_energy:
            np.copyto(self.energy, np.minimum(self.energy + self._energy_rate, self.energy_max), where=alive & self.has_energy)

    # ------------------------------------------------------------------ views
    @property
    def positions(self) -> np.ndarray:
        """``(B, U, 2)`` unit positions (a copy)."""
        return np.stack([self.x, self.y], axis=-1)
