"""The rules of a battle tick, each phase written once as a compiled loop over the units of a battle.

docs/reference/battle.md §6 orders the phases of a tick (1/16 game second). Every phase runs over
the battles ``first .. last - 1`` of a pass, one battle after the other; :func:`tick` runs the
phases in order for a pass, and :func:`run_ticks` advances a block of battles by ``n`` ticks, a
few battles at a time (``battles_per_pass`` of :data:`TICK_SETTINGS`: their state stays in the L1
cache from phase to phase, and a phase costs one call per pass, not one per battle):

- P1 the enemy AI (§5): :func:`enemy_orders` (E4-E6), :func:`enemy_healers` (E10) or
  :func:`attack_colossi` (E7);
- P2-P3 intent and movement with goal resolution and wall sliding (§4.3-§4.4): :func:`move`;
- P4 soft push-apart collision (§4.5): :func:`collide`;
- P5-P6 cooldowns, firing, special weapons and damage in the canonical hit order (§3.2, §3.3,
  §3.5): :func:`weapons` and :func:`apply_hits`; heals after the damage: :func:`heal`;
- P7 the off-creep decay of Zerg structures and deaths, P8 regeneration (§3.4):
  :func:`off_creep_decay`, :func:`deaths`, :func:`regenerate`.

Battles never read each other's state, so the order in which battles are advanced does not change
a trajectory: :mod:`depp_envs.battle.engine.sim` cuts big batches into blocks of battles run by
several threads with the same result bit for bit.

Every kernel reads its inputs from named numpy records, not positional lists: the units' state
(:data:`UNIT_STATE`, one row per battle and slot) and the battles' (:data:`BATTLE_STATE`), the
per-slot constants (:data:`SLOT_CONSTANTS`), the per-pair constants (:data:`PAIR_CONSTANTS`,
``[attacker, target]``), the terrain (one :data:`~depp_envs.battle.world.terrain.WORLD` record,
with its compiled lookups) and the per-map settings (:data:`TICK_SETTINGS`). Clamps are written
``a if a > b else b`` (max) and ``a if a < b else b`` (min), the operand numpy's ``maximum`` and
``minimum`` pick on ties, so that the recorded trajectories (tests/data/golden_hashes.json) keep
the sign of every zero.
Phase switches. The code that only some maps need (the healers of E10 and P6, the Colossus hunt
of E7, the line, splash and burst weapons of §3.3) sits behind switches: keyword arguments of
:func:`run_ticks` that are ``True`` where a map has the phase and ``None`` (left out) where it
has not, made by :func:`switches`. numba drops a branch ``if switch is not None`` from the
compiled code when the switch's type is None, so a map compiles only its own phases (each
combination once, on first use); it does so only for a test of a function argument against None
(a False value, or a flag read from :data:`TICK_SETTINGS`, compiles both branches), which is why
the switches travel as arguments from :func:`run_ticks` through :func:`tick` to each phase. A
switch says that the code exists; the settings still decide at run time (the healing switch with
``enemy_healers``, the Colossus switch with ``enemy_ai``). Cheap per-map differences (collision,
path planning, weapon jitter, shields, regeneration, decay) stay run-time settings. A new
optional phase takes a switch argument in :func:`run_ticks`, :func:`tick` and itself, an entry
in ``BattleSim.phases`` (sim.py) and a row in
``tests/battle/test_battle_kernels.py::test_a_map_compiles_only_its_own_phases``.
Small helpers that run per battle or per unit inside a phase (:func:`terrain_step`,
:func:`apply_hits`, :func:`splitmix_uniform`) are inlined; a compiled call costs more than their
work. Compiled code is cached on disk next to this file (``cache=True``) when the folder is writable.
"""

from __future__ import annotations

from typing import Literal

import numba
import numpy as np

from depp_envs.battle.data.maps import MAX_UNITS_PER_SIDE
from depp_envs.battle.data.units import (
    AIR,
    CLIFF_WALKER,
    EFFECT_LINE,
    EFFECT_SPLASH,
    SHIELD_REGEN_DELAY_TICKS,
    SHIELD_REGEN_PER_TICK,
    ZERG_REGEN_PER_TICK,
)
from depp_envs.battle.world.terrain import clamp_to_map, resolve_goal, traversable

# order kinds (docs/reference/battle.md §4.1)
#: a phase switch: True where a map has the phase, None where it has not (never False: see above)
Switch = Literal[True] | None
IDLE, MOVE, ATTACK, HEAL, ATTACK_MOVE = 0, 1, 2, 3, 4
# enemy AI of a map (docs/reference/battle.md §5): none (order-driven enemies), E4-E6, E7
ENEMY_AI_NONE, ENEMY_AI_STANDARD, ENEMY_AI_ATTACK_COLOSSI = 0, 1, 2
# special weapons (docs/reference/battle.md §3.3)
LINE_HALF_LENGTH, LINE_HALF_WIDTH = 0.15, 1.4  # Colossus: rectangle along / across the attack line
SPLASH_RADIUS = 2.2  # Baneling: centre-to-edge radius of the explosion
HEAL_ACQUIRE = 5.0  # E10: an enemy Medivac heals targets within 5 + radii
HEALER_STAND = 1.0  # E10: without a target it stands within 1.0 of its side's centroid
# counter-based uniforms (docs/reference/battle.md §8.2): SplitMix64
SPLITMIX_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
SPLITMIX_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
SPLITMIX_MIX2 = np.uint64(0x94D049BB133111EB)


#: one unit of one battle: the dynamic state (allies first, then enemies; slots never move)
UNIT_STATE = np.dtype(
    [
        ("x", np.float64),
        ("y", np.float64),
        ("hp", np.float64),
        ("shield", np.float64),
        ("energy", np.float64),
        ("cooldown", np.float64),
        ("goal_x", np.float64),
        ("goal_y", np.float64),
        ("last_hit", np.int64),  # tick of the last hit taken
        ("order_target", np.int64),  # slot
        ("attack_count", np.int64),  # shots fired this episode (the jitter stream's counter)
        ("fired_target", np.int64),  # last target fired at in the current agent step, -1 if none
        ("order_kind", np.int8),  # IDLE .. ATTACK_MOVE
        ("alive", np.bool_),
        ("pending_burst", np.bool_),  # a Baneling killed by damage, bursting next tick (§3.3)
        ("exploded", np.bool_),  # a Baneling that exploded this tick (set in P5, read in P7)
    ],
    align=True,
)
#: one battle's counters
BATTLE_STATE = np.dtype([("tick_count", np.int64), ("episode_key", np.uint64)], align=True)
#: per-slot constants of one map, gathered from the unit table
SLOT_CONSTANTS = np.dtype(
    [
        ("radius", np.float64),
        ("step_length", np.float64),  # distance per tick
        ("hp_max", np.float64),
        ("shield_max", np.float64),
        ("armor", np.float64),
        ("energy_max", np.float64),
        ("energy_rate", np.float64),  # per tick
        ("cooldown_period", np.float64),  # ticks
        ("reach_base", np.float64),  # weapon range + own radius
        ("heal_rate", np.float64),  # HP per tick (healers), else 0
        ("decay", np.float64),  # HP lost per tick off creep (Zerg structures), else 0
        ("mobility", np.int64),  # mobility class
        ("hits", np.int64),  # hits per shot
        ("effect", np.int64),  # weapon effect
        ("default_enemy_kind", np.int64),  # an enemy's order without a target (IDLE or ATTACK_MOVE)
        ("mobile", np.bool_),
        ("has_shield", np.bool_),
        ("zerg_regen", np.bool_),
        ("has_energy", np.bool_),
        ("is_enemy", np.bool_),
        ("is_healer", np.bool_),
        ("splash_hittable", np.bool_),  # line and splash weapons hit everything but air units
    ],
    align=True,
)
#: per-pair constants [attacker or unit i, target or unit j]
#: slots a battle can have (two sides of at most MAX_UNITS_PER_SIDE), plus the one extra entry of the counting sort
MAX_SLOTS = 2 * MAX_UNITS_PER_SIDE + 1
_PAIRS = (MAX_SLOTS, MAX_SLOTS)
#: per-pair constants ``[i, j]`` of one map, one contiguous table per field (rows are what the
#: inner loops sweep); the unused part beyond U x U is never touched (zero pages)
PAIR_CONSTANTS = np.dtype(
    [
        ("raw_damage", np.float64, _PAIRS),  # damage of one hit of i on j before shields and armor
        ("acquire_limit2", np.float64, _PAIRS),  # enemy i, ally j: squared acquire distance, centre to centre (structures: reach)
        ("rsum2", np.float64, _PAIRS),  # squared sum of radii of a colliding pair (-1: never collide)
        ("rsum", np.float64, _PAIRS),  # sum of radii
        ("push_weight", np.float64, _PAIRS),  # share of the overlap unit i moves
        ("degenerate_nx", np.float64, _PAIRS),  # push direction of coincident units
        ("degenerate_ny", np.float64, _PAIRS),
        ("can_target", np.uint8, _PAIRS),
        ("heal_ok", np.uint8, _PAIRS),  # healer i may heal j
    ],
    align=True,
)
#: per-map settings of a tick (a one-element array)
TICK_SETTINGS = np.dtype(
    [
        ("n_agents", np.int64),
        ("enemy_ai", np.int64),  # ENEMY_AI_NONE, ENEMY_AI_STANDARD or ENEMY_AI_ATTACK_COLOSSI
        ("enemy_healers", np.bool_),  # some enemy is a healer (E10)
        ("any_collision", np.bool_),
        ("cooldown_jitter", np.bool_),  # SC2's random weapon delay, U[-1, +2] ticks per shot (§3.5 T4)
        ("path_planning", np.bool_),
        ("any_shield", np.bool_),
        ("any_zerg_regen", np.bool_),
        ("any_energy", np.bool_),
        ("any_decay", np.bool_),  # some unit is a Zerg structure (off creep, §3.4)
        ("battles_per_pass", np.int64),  # battles run phase by phase together: their state stays in the L1 cache
    ],
    align=True,
)
#: per-unit work buffers of one thread, one contiguous array per field (``us.next_x[i]``)
SCRATCH = np.dtype(
    [
        ("next_x", np.float64, (MAX_SLOTS,)),
        ("next_y", np.float64, (MAX_SLOTS,)),
        ("heal_amount", np.float64, (MAX_SLOTS,)),
        ("source", np.int64, (MAX_SLOTS,)),  # units dealing damage this tick: bursts (-1 - slot), then attackers
        ("count", np.int64, (MAX_SLOTS,)),  # hits per target, then the end of each target's group
        ("pos_x", np.float64, (MAX_SLOTS,)),  # positions and liveness of one battle, contiguous for the pair loops
        ("pos_y", np.float64, (MAX_SLOTS,)),
        ("alive", np.uint8, (MAX_SLOTS,)),
        ("overlap", np.uint8, (MAX_SLOTS,)),
    ],
    align=True,
)
#: the hits of one tick of one battle, in emission order and grouped by target
HIT = np.dtype([("target", np.int64), ("raw", np.float64), ("sorted_target", np.int64), ("sorted_raw", np.float64)], align=True)


def make_scratch(max_hits: int) -> tuple[np.ndarray, np.ndarray]:
    """Work buffers of one thread (a one-element SCRATCH array) for battles with at most ``max_hits`` hits per tick."""
    return np.zeros(1, dtype=SCRATCH), np.zeros(max(max_hits, 1), dtype=HIT)


_jit = numba.njit(cache=True, nogil=True)
# the phases are called from the compiled entry points only: no Python wrapper to build
_phase = numba.njit(cache=True, nogil=True, no_cpython_wrapper=True)
# small helpers called per battle or per unit inside the phases: inlined (a call costs more than their work)
_helper = numba.njit(cache=True, nogil=True, no_cpython_wrapper=True, inline="always")


# ---------------------------------------------------------------------- numbers
@_helper
def splitmix_uniform(key: np.uint64, slot: int, counter: int) -> float:
    """The counter-based uniform in [0, 1) of §8.2: SplitMix64 of key + golden * (2^32 slot + counter + 1)."""
    z = key + SPLITMIX_GOLDEN * ((np.uint64(slot) << np.uint64(32)) + np.uint64(counter) + np.uint64(1))
    z = (z ^ (z >> np.uint64(30))) * SPLITMIX_MIX1
    z = (z ^ (z >> np.uint64(27))) * SPLITMIX_MIX2
    z = z ^ (z >> np.uint64(31))
    return np.float64(z >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@_phase
def pairwise_sum(values: np.ndarray, n: int) -> float:
    """``values[:n].sum()`` in numpy's summation order (8 partial sums from 8 values on, n <= 128)."""
    if n < 8:
        total = 0.0
        for i in range(n):
            total += values[i]
        return total
    r0, r1, r2, r3 = values[0], values[1], values[2], values[3]
    r4, r5, r6, r7 = values[4], values[5], values[6], values[7]
    i = 8
    while i < n - n % 8:
        r0 += values[i]
        r1 += values[i + 1]
        r2 += values[i + 2]
        r3 += values[i + 3]
        r4 += values[i + 4]
        r5 += values[i + 5]
        r6 += values[i + 6]
        r7 += values[i + 7]
        i += 8
    total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        total += values[i]
        i += 1
    return total


# ---------------------------------------------------------------------- terrain (§4.4 step 5)
@_helper
def terrain_step(s: np.ndarray, c: np.ndarray, w: np.void, b: int, us: np.void) -> None:
    """Every unit of battle b to its point ``us.next_x[i], us.next_y[i]``: kept if traversable, else slid
    along x, then y, else the unit stays; air units are clamped to the map square."""
    for i in range(s.shape[1]):
        u = s[b, i]
        m = c[i].mobility
        nx = us.next_x[i]
        ny = us.next_y[i]
        if m == AIR:
            u.x = clamp_to_map(nx)
            u.y = clamp_to_map(ny)
        elif traversable(w, m, nx, ny):
            u.x = nx
            u.y = ny
        elif traversable(w, m, nx, u.y):
            u.x = nx
        elif traversable(w, m, u.x, ny):
            u.y = ny


# ---------------------------------------------------------------------- P1 enemy AI (§5)
@_phase
def enemy_orders(s: np.ndarray, c: np.ndarray, p: np.void, n_agents: int, first: int, last: int) -> None:
    """E4-E6: keep each enemy's valid target while in reach or (mobile) while it attacks this enemy;
    else acquire the nearest valid ally within the acquire limit or (mobile) attacking this enemy
    (ties: lowest slot); else the map's default order. Only ally orders are read besides each
    enemy's own, so enemies are updated one by one."""
    for b in range(first, last):
        for e in range(n_agents, s.shape[1]):
            me = s[b, e]
            if not me.alive:
                me.order_kind = c[e].default_enemy_kind
                me.order_target = 0
                continue
            keep = False
            if me.order_kind == ATTACK:  # E4
                t = me.order_target
                target = s[b, t]
                if target.alive and p.can_target[e, t]:
                    dx = target.x - me.x
                    dy = target.y - me.y
                    reach = c[e].reach_base + c[t].radius
                    in_reach = dx * dx + dy * dy <= reach * reach
                    keep = in_reach or (c[e].mobile and target.order_kind == ATTACK and target.order_target == e)
            if keep:
                continue
            found = False  # E5
            best = 0
            best_d2 = np.inf
            for a in range(n_agents):
                ally = s[b, a]
                if not (ally.alive and p.can_target[e, a]):
                    continue
                dx = ally.x - me.x
                dy = ally.y - me.y
                d2 = dx * dx + dy * dy
                candidate = d2 <= p.acquire_limit2[e, a]
                if not candidate and c[e].mobile:
                    candidate = ally.order_kind == ATTACK and ally.order_target == e
                if candidate and (not found or d2 < best_d2):
                    found = True
                    best = a
                    best_d2 = d2
            if found:
                me.order_kind = ATTACK
                me.order_target = best
            else:  # E6
                me.order_kind = c[e].default_enemy_kind
                me.order_target = 0


@_phase
def enemy_healers(s: np.ndarray, c: np.ndarray, p: np.void, n_agents: int, first: int, last: int, us: np.void) -> None:
    """E10: an enemy healer heals the damaged Biological unit of its side with the lowest HP
    fraction within reach (ties: nearest, then lowest slot) and keeps it until it is full, dead or
    out of reach; without a target it moves to the centroid of its side's alive non-healer units."""
    U = s.shape[1]
    for b in range(first, last):
        nE = U - n_agents
        for h in range(n_agents, U):
            if not c[h].is_healer:
                continue
            healer = s[b, h]
            keep = False
            found = False
            best = 0
            best_frac = np.inf
            best_d2 = np.inf
            for v in range(n_agents, U):
                other = s[b, v]
                dx = other.x - healer.x
                dy = other.y - healer.y
                d2 = dx * dx + dy * dy
                limit = HEAL_ACQUIRE + c[h].radius + c[v].radius
                frac = other.hp / c[v].hp_max
                if not (other.alive and p.heal_ok[h, v] and frac < 1.0 and d2 <= limit * limit):
                    continue
                keep = keep or v == healer.order_target
                if not found or frac < best_frac or (frac == best_frac and d2 < best_d2):
                    found = True
                    best = v
                    best_frac = frac
                    best_d2 = d2
            keep = keep and healer.order_kind == HEAL and healer.alive
            if keep or found:
                healer.order_kind = HEAL
                healer.order_target = healer.order_target if keep else best
                continue
            n_body = 0
            for o in range(nE):  # the centroid, summed in numpy's order of a row sum
                v = n_agents + o
                body = s[b, v].alive and not c[v].is_healer
                n_body += body
                us.next_x[o] = s[b, v].x if body else 0.0
                us.next_y[o] = s[b, v].y if body else 0.0
            centre_x = pairwise_sum(us.next_x, nE) / max(n_body, 1)
            centre_y = pairwise_sum(us.next_y, nE) / max(n_body, 1)
            far = (healer.x - centre_x) ** 2 + (healer.y - centre_y) ** 2 > HEALER_STAND**2
            healer.order_kind = MOVE if (far and n_body > 0) else IDLE
            healer.order_target = 0
            healer.goal_x = centre_x
            healer.goal_y = centre_y


@_phase
def attack_colossi(s: np.ndarray, c: np.ndarray, p: np.void, n_agents: int, first: int, last: int) -> None:
    """E7 (2c_vs_64zg): every enemy attacks the nearest alive ally cliff-walker (ties: lowest slot),
    chosen once and replaced only when it dies."""
    for b in range(first, last):
        for e in range(n_agents, s.shape[1]):
            me = s[b, e]
            if not me.alive or (me.order_kind == ATTACK and s[b, me.order_target].alive):
                continue
            found = False
            best = 0
            best_d2 = np.inf
            for a in range(n_agents):
                ally = s[b, a]
                if not (c[a].mobility == CLIFF_WALKER and ally.alive and p.can_target[e, a]):
                    continue
                dx = ally.x - me.x
                dy = ally.y - me.y
                d2 = dx * dx + dy * dy
                if not found or d2 < best_d2:
                    found = True
                    best = a
                    best_d2 = d2
            if found:
                me.order_kind = ATTACK
                me.order_target = best


# ---------------------------------------------------------------------- P2-P3 movement (§4.4)
@_phase
def move(s: np.ndarray, c: np.ndarray, w: np.void, path_planning: bool, first: int, last: int, us: np.void) -> None:
    """Every alive mobile unit with a target out of reach steers at it, with a move or attack-move
    order at its goal, from the start-of-phase positions: one step toward the waypoint, arriving at
    the goal within one step (a finished move becomes idle); then the terrain step."""
    for b in range(first, last):
        any_moving = False
        for i in range(s.shape[1]):
            u = s[b, i]
            us.next_x[i] = u.x
            us.next_y[i] = u.y
            if not (u.alive and c[i].mobile):
                continue
            k = u.order_kind
            if k in (ATTACK, HEAL):
                t = u.order_target
                gx = s[b, t].x
                gy = s[b, t].y
                reach = c[i].reach_base + c[t].radius
                dx = gx - u.x
                dy = gy - u.y
                if dx * dx + dy * dy <= reach * reach:
                    continue
                to_goal = False
            elif k in (MOVE, ATTACK_MOVE):
                gx = u.goal_x
                gy = u.goal_y
                to_goal = True
            else:
                continue
            any_moving = True
            qx, qy, ax, ay = resolve_goal(w, c[i].mobility, path_planning, u.x, u.y, gx, gy)
            vx = ax - u.x
            vy = ay - u.y
            dist = np.sqrt(vx * vx + vy * vy)
            step = c[i].step_length
            if to_goal and ax == qx and ay == qy and dist <= step:
                us.next_x[i] = qx
                us.next_y[i] = qy
                if k == MOVE:
                    u.order_kind = IDLE
            else:
                scale = (step / (dist if dist > 1e-9 else 1e-9)) * (1.0 if dist > 1e-9 else 0.0)
                us.next_x[i] = u.x + vx * scale
                us.next_y[i] = u.y + vy * scale
        if any_moving:
            terrain_step(s, c, w, b, us)


# ---------------------------------------------------------------------- P4 collision (§4.5)
@_phase
def collide(s: np.ndarray, c: np.ndarray, p: np.void, w: np.void, first: int, last: int, us: np.void) -> None:
    """One Jacobi push-apart pass: every overlapping colliding pair of alive units (d < r_i + r_j)
    moves unit i by ``w_ij (r_i + r_j - d)`` away from j, summed over j ascending; then the terrain
    step. The overlap test of a row runs over contiguous copies (vectorised); the pushes only over
    the overlapping pairs."""
    U = s.shape[1]
    for b in range(first, last):
        for j in range(U):
            us.pos_x[j] = s[b, j].x
            us.pos_y[j] = s[b, j].y
            us.alive[j] = s[b, j].alive
        px = us.pos_x
        py = us.pos_y
        alive = us.alive
        overlap = us.overlap
        count = 0
        for i in range(U):
            xi = px[i]
            yi = py[i]
            sx = 0.0
            sy = 0.0
            if alive[i]:
                rsum2 = p.rsum2[i]  # -1 for pairs that never collide
                n_overlap = 0
                for j in range(U):  # branch-free: vectorised
                    ddx = xi - px[j]
                    ddy = yi - py[j]
                    hit = (ddx * ddx + ddy * ddy < rsum2[j]) & (alive[j] != 0)
                    overlap[j] = hit
                    n_overlap += hit
                if n_overlap:
                    for j in range(U):
                        if not overlap[j]:
                            continue
                        count += 1
                        ddx = xi - px[j]
                        ddy = yi - py[j]
                        dist = np.sqrt(ddx * ddx + ddy * ddy)
                        amount = p.push_weight[i, j] * (p.rsum[i, j] - dist)
                        if dist < 1e-9:
                            nx = p.degenerate_nx[i, j]
                            ny = p.degenerate_ny[i, j]
                        else:
                            nx = ddx / dist
                            ny = ddy / dist
                        sx += amount * nx
                        sy += amount * ny
            us.next_x[i] = xi + sx
            us.next_y[i] = yi + sy
        if count:
            terrain_step(s, c, w, b, us)


# ---------------------------------------------------------------------- P5-P6 weapons and damage (§3.2-§3.5)
@_helper
def apply_hits(s: np.ndarray, bs: np.ndarray, c: np.ndarray, b: int, n: int, us: np.void, hits: np.ndarray) -> None:
    """D2-D6: apply the ``n`` hits ``hits[:n]`` (target, raw damage) of battle b, given in emission
    order, grouped by target slot (stable). On each target in turn, shields absorb first (no
    armor); the HP part is reduced by armor, at least 0.5 on an unshielded hit."""
    U = s.shape[1]
    for t in range(U + 1):
        us.count[t] = 0
    for k in range(n):
        us.count[hits[k].target + 1] += 1
    for t in range(U):
        us.count[t + 1] += us.count[t]
    for k in range(n):  # counting sort by target; us.count[t] becomes the end of target t's group
        t = hits[k].target
        hits[us.count[t]].sorted_target = t
        hits[us.count[t]].sorted_raw = hits[k].raw
        us.count[t] += 1
    tick = bs[b].tick_count
    shield_before = 0.0
    absorbed = 0.0
    for k in range(n):
        t = hits[k].sorted_target
        r = hits[k].sorted_raw
        unit = s[b, t]
        if k == 0 or t != hits[k - 1].sorted_target:
            shield_before = unit.shield
            absorbed = 0.0
        v = shield_before - absorbed  # the shield left before this hit
        absorbed += r
        left = v if v > 0.0 else 0.0
        if left >= r:
            hp_loss = 0.0
        elif left > 0.0:
            v = r - left - c[t].armor
            hp_loss = v if v > 0.0 else 0.0
        else:
            v = r - c[t].armor
            hp_loss = v if v > 0.5 else 0.5
        unit.hp -= hp_loss
        unit.shield -= left if left < r else r
        unit.last_hit = tick


@_phase
def area_hits(s: np.ndarray, c: np.ndarray, p: np.void, b: int, a: int, target: int, n_hits: int, n: int, hits: np.ndarray) -> int:
    """Emit the hits of one line or splash source ``a`` after the first ``n`` (a firing attacker,
    or a bursting Baneling with ``target`` -1), each hit to its affected units in slot order;
    returns the new number of hits."""
    src = s[b, a]
    line = c[a].effect == EFFECT_LINE and target >= 0
    tx = ty = ux = uy = 0.0
    if line:
        tx = s[b, target].x
        ty = s[b, target].y
        ux = tx - src.x
        uy = ty - src.y
        norm = np.hypot(ux, uy)
        norm = norm if norm > 1e-12 else 1e-12
        ux = ux / norm
        uy = uy / norm
    for _ in range(n_hits):
        for v in range(s.shape[1]):
            other = s[b, v]
            hit = v == target and line  # a Colossus always hits its primary target
            if not hit and other.alive and c[a].is_enemy != c[v].is_enemy and c[v].splash_hittable:
                r = c[v].radius
                if line:
                    rx = other.x - tx
                    ry = other.y - ty
                    du = abs(rx * ux + ry * uy) - LINE_HALF_LENGTH
                    du = du if du > 0.0 else 0.0
                    dv = abs(-rx * uy + ry * ux) - LINE_HALF_WIDTH
                    dv = dv if dv > 0.0 else 0.0
                    hit = du * du + dv * dv <= r * r
                else:
                    dx = other.x - src.x
                    dy = other.y - src.y
                    limit = SPLASH_RADIUS + r
                    hit = dx * dx + dy * dy <= limit * limit
            if hit:
                hits[n].target = v
                hits[n].raw = p.raw_damage[a, v]
                n += 1
    return n


@_phase
def weapons(s: np.ndarray, bs: np.ndarray, c: np.ndarray, p: np.void, special: Switch, jitter: bool, first: int, last: int,
            us: np.void, hits: np.ndarray) -> None:  # fmt: skip
    """P5-P6: every alive unit's cooldown ticks down; a unit with an attack order, a ready weapon
    and its target in reach fires (period plus SC2's jitter, T4); then the damage of the tick in
    the canonical order (D6): pending Baneling bursts by slot, then the shots by attacker slot, hit
    1 before hit 2; a Baneling that fired explodes and dies."""
    U = s.shape[1]
    for b in range(first, last):
        n_sources = np.int64(0)  # typed counters: a literal 0 would compile the callees a second time
        if special is not None:
            for a in range(U):
                s[b, a].exploded = False
                if s[b, a].pending_burst:
                    s[b, a].pending_burst = False
                    us.source[n_sources] = -1 - a  # a burst: no target
                    n_sources += 1
        n = np.int64(0)
        for a in range(U):
            u = s[b, a]
            if not u.alive:
                continue
            cd = u.cooldown - 1.0
            u.cooldown = cd
            if u.order_kind != ATTACK:
                continue
            t = u.order_target
            dx = s[b, t].x - u.x
            dy = s[b, t].y - u.y
            reach = c[a].reach_base + c[t].radius
            if not (cd <= 1e-6 and dx * dx + dy * dy <= reach * reach):
                continue
            period = (cd if cd > -1.0 else 0.0) + c[a].cooldown_period
            if jitter:
                period += -1.0 + 3.0 * splitmix_uniform(bs[b].episode_key, a, u.attack_count)
            u.cooldown = period
            u.attack_count += 1
            u.fired_target = t
            if special is not None:
                us.source[n_sources] = a
                n_sources += 1
            else:
                for _ in range(c[a].hits):
                    hits[n].target = t
                    hits[n].raw = p.raw_damage[a, t]
                    n += 1
        if special is not None:
            for k in range(n_sources):
                a = us.source[k]
                if a < 0:  # the burst of a Baneling killed last tick
                    n = area_hits(s, c, p, b, -1 - a, np.int64(-1), np.int64(1), n, hits)
                    continue
                t = s[b, a].fired_target
                if c[a].effect == EFFECT_LINE or c[a].effect == EFFECT_SPLASH:
                    n = area_hits(s, c, p, b, a, t, c[a].hits, n, hits)
                else:
                    for _ in range(c[a].hits):
                        hits[n].target = t
                        hits[n].raw = p.raw_damage[a, t]
                        n += 1
        if n:
            apply_hits(s, bs, c, b, n, us, hits)
        if special is not None:
            for k in range(n_sources):
                a = us.source[k]
                if a >= 0 and c[a].effect == EFFECT_SPLASH:  # the Baneling explodes (P7 counts the death)
                    s[b, a].hp = 0.0
                    s[b, a].shield = 0.0
                    s[b, a].exploded = True


@_phase
def heal(s: np.ndarray, c: np.ndarray, first: int, last: int, us: np.void) -> None:
    """§3.3: each healer with a heal order and its alive, damaged target in reach heals
    min(rate, missing HP, 3 energy) per tick, all amounts from the HP after this tick's damage,
    and spends a third of it as energy; a target's HP never exceeds its maximum."""
    U = s.shape[1]
    for b in range(first, last):
        any_heal = False
        for a in range(U):
            u = s[b, a]
            us.heal_amount[a] = -1.0
            if not (u.alive and u.order_kind == HEAL):
                continue
            t = u.order_target
            target = s[b, t]
            dx = target.x - u.x
            dy = target.y - u.y
            reach = c[a].reach_base + c[t].radius
            if not (dx * dx + dy * dy <= reach * reach and target.alive and target.hp > 0.0):
                continue
            v = c[a].heal_rate
            missing = c[t].hp_max - target.hp
            v = v if v < missing else missing
            energy = 3.0 * u.energy
            v = v if v < energy else energy
            us.heal_amount[a] = v if v > 0.0 else 0.0
            any_heal = True
        if not any_heal:
            continue
        for a in range(U):
            if us.heal_amount[a] >= 0.0:
                s[b, s[b, a].order_target].hp += us.heal_amount[a]
        for a in range(U):
            if us.heal_amount[a] >= 0.0:
                t = s[b, a].order_target
                hp = s[b, t].hp
                s[b, t].hp = hp if hp < c[t].hp_max else c[t].hp_max
                s[b, a].energy -= us.heal_amount[a] / 3.0


# ---------------------------------------------------------------------- P7-P8 (§3.2 D7, §3.4)
@_phase
def off_creep_decay(s: np.ndarray, c: np.ndarray, first: int, last: int) -> None:
    """P7, first: every alive Zerg structure loses its off-creep decay (§3.4); it is not a hit."""
    for b in range(first, last):
        for v in range(s.shape[1]):
            if s[b, v].alive and c[v].decay > 0.0:
                s[b, v].hp -= c[v].decay


@_phase
def deaths(s: np.ndarray, c: np.ndarray, special: Switch, first: int, last: int) -> None:
    """P7: units at HP <= 0 die (HP and shield 0); a Baneling killed by damage bursts next tick;
    orders on dead targets end."""
    U = s.shape[1]
    for b in range(first, last):
        died = False
        for v in range(U):
            u = s[b, v]
            if u.alive and u.hp <= 0.0:
                died = True
                if special is not None and c[v].effect == EFFECT_SPLASH and not u.exploded:
                    u.pending_burst = True
                u.alive = False
                u.hp = 0.0
                u.shield = 0.0
        if died:
            for v in range(U):
                u = s[b, v]
                if (u.order_kind == ATTACK or u.order_kind == HEAL) and not s[b, u.order_target].alive:
                    u.order_kind = IDLE


@_phase
def regenerate(s: np.ndarray, bs: np.ndarray, c: np.ndarray, cfg, first: int, last: int) -> None:  # noqa: ANN001
    """P8: Protoss shields after 160 ticks without a hit, Zerg HP, energy; never above the maximum."""
    for b in range(first, last):
        tick = bs[b].tick_count
        for v in range(s.shape[1]):
            u = s[b, v]
            if not u.alive:
                continue
            cv = c[v]
            if cfg.any_shield and cv.has_shield and tick - u.last_hit >= SHIELD_REGEN_DELAY_TICKS and u.shield < cv.shield_max:
                value = u.shield + SHIELD_REGEN_PER_TICK
                u.shield = value if value < cv.shield_max else cv.shield_max
            if cfg.any_zerg_regen and cv.zerg_regen:
                value = u.hp + ZERG_REGEN_PER_TICK
                u.hp = value if value < cv.hp_max else cv.hp_max
            if cfg.any_energy and cv.has_energy:
                value = u.energy + cv.energy_rate
                u.energy = value if value < cv.energy_max else cv.energy_max


# ---------------------------------------------------------------------- the tick (§6)
@_phase
def tick(s: np.ndarray, bs: np.ndarray, c: np.ndarray, p: np.void, w: np.void, cfg, first: int, last: int,  # noqa: ANN001
         us: np.void, hits: np.ndarray, healing: Switch, colossi: Switch, special: Switch) -> None:  # fmt: skip
    """One tick of battles ``first .. last - 1``: phases P1-P8 in the order of docs/reference/battle.md §6
    (``healing``, ``colossi``, ``special``: the phase switches of :func:`run_ticks`)."""
    if cfg.enemy_ai == ENEMY_AI_STANDARD:  # P1
        enemy_orders(s, c, p, cfg.n_agents, first, last)
        if healing is not None and cfg.enemy_healers:
            enemy_healers(s, c, p, cfg.n_agents, first, last, us)
    elif colossi is not None and cfg.enemy_ai == ENEMY_AI_ATTACK_COLOSSI:
        attack_colossi(s, c, p, cfg.n_agents, first, last)
    move(s, c, w, cfg.path_planning, first, last, us)  # P2, P3
    if cfg.any_collision:
        collide(s, c, p, w, first, last, us)  # P4
    weapons(s, bs, c, p, special, cfg.cooldown_jitter, first, last, us, hits)  # P5, P6
    if healing is not None:
        heal(s, c, first, last, us)  # P6: heals after the damage
    if cfg.any_decay:
        off_creep_decay(s, c, first, last)  # P7
    deaths(s, c, special, first, last)  # P7
    regenerate(s, bs, c, cfg, first, last)  # P8
    for b in range(first, last):
        bs[b].tick_count += 1


@_jit
def run_ticks(n_ticks: int, s: np.ndarray, bs: np.ndarray, c: np.ndarray, pairs: np.ndarray, world: np.ndarray, settings: np.ndarray,
              scratch: np.ndarray, hits: np.ndarray, first: int, last: int,
              healing: Switch = None, colossi: Switch = None, special: Switch = None) -> None:  # fmt: skip
    """Advance battles ``first .. last - 1`` by ``n_ticks`` ticks each (``pairs``, ``world``,
    ``settings`` and ``scratch``: one-element PAIR_CONSTANTS, WORLD, TICK_SETTINGS and SCRATCH arrays).

    The phase switches (:func:`switches`) are True where the map has healers (E10 and the
    heals of P6), the Colossus hunt (E7) or line, splash and burst weapons (§3.3), and None
    where it has not.

    A few battles at a time (``battles_per_pass``) run all their ticks: each phase is one call over
    those battles, whose state stays in the cache from phase to phase."""
    p = pairs[0]
    cfg = settings[0]
    w = world[0]
    us = scratch[0]
    step = cfg.battles_per_pass
    for start in range(first, last, step):
        end = start + step if start + step < last else last
        for _ in range(n_ticks):
            tick(s, bs, c, p, w, cfg, start, end, us, hits, healing, colossi, special)


def switches(**present: bool) -> dict[str, Literal[True]]:
    """The switch arguments of a compiled function (:func:`run_ticks`, the feature writer) from
    ``name=whether the map has it``: the present ones as True, the others left out (None)."""
    return {name: True for name, here in present.items() if here}


@_jit
def apply_hits_of_battle(s: np.ndarray, bs: np.ndarray, c: np.ndarray, b: int, targets: np.ndarray, raws: np.ndarray,
                         scratch: np.ndarray, hits: np.ndarray) -> None:  # fmt: skip
    """:func:`apply_hits` for hits given as arrays (tests and scenario tools)."""
    us = scratch[0]
    for k in range(targets.shape[0]):
        hits[k].target = targets[k]
        hits[k].raw = raws[k]
    apply_hits(s, bs, c, b, targets.shape[0], us, hits)
