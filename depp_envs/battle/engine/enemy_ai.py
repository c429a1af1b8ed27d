"""The scripted enemy that replaces SC2's built-in AI (docs/reference/battle.md §5), vectorised over battles.

Every tick (phase P1), from the start-of-tick state, each alive enemy:

- keeps its target while it is valid and either within weapon reach or attacking this enemy
  (retaliation: an ally "attacks" an enemy iff its order is attack on that enemy, at any
  distance); a structure drops its target whenever it is out of reach (E4);
- without a target, acquires the nearest valid ally within its acquire range, or (mobile units
  only) any valid ally attacking it; ties go to the lowest slot (E5);
- with a target, behaves as attack(target); without, continues its attack-move to the map's point
  and stands there, still acquiring (E6).

On 2c_vs_64zg (E7, order kind ``"attack_colossi"``) each enemy instead always targets the nearest
alive ally Colossus, chosen at the first tick and replaced only when that Colossus dies.

The AI writes the enemies' orders into the engine's order arrays; movement and firing are then
the same code as for the agents' units.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from depp_envs.battle.engine import compiled

if TYPE_CHECKING:
    from depp_envs.battle.engine.sim import BattleSim

ATTACK = 2  # same value as depp_envs.battle.engine.sim.ATTACK (imported lazily there)


def update_enemy_orders(sim: BattleSim) -> None:
    """P1: drop, keep or acquire each enemy's target and write the enemy orders."""
    if sim.layout.enemy_order_kind == "attack_colossi":
        _attack_colossi(sim)
        return
    if sim._use_numba:
        compiled.enemy_orders(
            sim.x,
            sim.y,
            sim.alive,
            sim.order_kind,
            sim.order_target,
            sim.n_agents,
            sim.can_target,
            sim.reach_base,
            sim.radius,
            sim.mobile,
            sim.acquire_limit2,
            sim.default_enemy_kind,
        )
        if sim._has_heal and sim.is_healer[sim.n_agents :].any():
            _enemy_healers(sim)
        return
    nA, U = sim.n_agents, sim.n_units
    alive = sim.alive
    alive_flat = alive.ravel()
    kind = sim.order_kind
    target = sim.order_target
    kind_e = kind[:, nA:]
    target_e = target[:, nA:]
    alive_e = alive[:, nA:]
    row = sim._row_offset
    slots_e = sim.enemy_slots
    mobile_e = sim.mobile[nA:]
    # ---- E4: keep or drop the current target
    has = (kind_e == ATTACK) & alive_e
    flat_t = row + target_e
    valid = has & alive_flat[flat_t] & sim._can_target_flat[slots_e * U + target_e]
    ex, ey = sim.x[:, nA:], sim.y[:, nA:]
    dx = sim.x.ravel()[flat_t] - ex
    dy = sim.y.ravel()[flat_t] - ey
    reach = sim.reach_base[nA:] + sim.radius[target_e]
    in_reach = dx * dx + dy * dy <= reach * reach
    attacks_me = (kind.ravel()[flat_t] == ATTACK) & (target.ravel()[flat_t] == slots_e)
    keep = valid & (in_reach | (attacks_me & mobile_e))
    new_target = target_e
    need = alive_e & ~keep
    if need.any():
        # cheap exact pre-filter: an enemy can only acquire if the bounding box of the alive allies
        # is within its largest acquire limit, or if some ally attacks it
        ally_alive = alive[:, :nA]
        big = 1.0e9  # battles without alive allies get an empty (inverted) box: nothing is near
        ax_, ay_ = sim.x[:, :nA], sim.y[:, :nA]
        x0 = np.where(ally_alive, ax_, big).min(axis=1)[:, None]
        x1 = np.where(ally_alive, ax_, -big).max(axis=1)[:, None]
        y0 = np.where(ally_alive, ay_, big).min(axis=1)[:, None]
        y1 = np.where(ally_alive, ay_, -big).max(axis=1)[:, None]
        bdx = np.maximum(np.maximum(x0 - ex, ex - x1), 0.0)
        bdy = np.maximum(np.maximum(y0 - ey, ey - y1), 0.0)
        near = bdx * bdx + bdy * bdy <= sim.max_acquire_limit2[None, :]
        attacking_ally = (kind[:, :nA] == ATTACK) & ally_alive
        if attacking_ally.any():
            hit = np.zeros(alive.size, dtype=bool)
            hit[(row + target[:, :nA])[attacking_ally]] = True
            near |= hit.reshape(alive.shape)[:, nA:] & mobile_e
        need &= near
    if need.any():
        # ---- E5: acquire, only for the enemies that may find a target: (K, nA) distances
        kb, ke = np.nonzero(need)
        ax, ay = sim.x[kb, :nA], sim.y[kb, :nA]
        ddx = ax - ex[kb, ke][:, None]
        ddy = ay - ey[kb, ke][:, None]
        d2 = ddx * ddx + ddy * ddy  # (K, nA)
        limit = sim.acquire_limit2[ke]  # (K, nA): squared acquire (structures: reach) limit per pair
        ok = sim.can_target[nA + ke, :nA] & alive[kb, :nA]
        cand = d2 <= limit
        if mobile_e.any():
            attacking = (kind[kb, :nA] == ATTACK) & (target[kb, :nA] == (nA + ke)[:, None])
            cand |= attacking & mobile_e[ke][:, None]
        cand &= ok
        found = cand.any(axis=1)
        if found.any():
            best = np.where(cand, d2, np.inf).argmin(axis=1)
            keep = keep.copy()
            new_target = target_e.copy()
            keep[kb[found], ke[found]] = True
            new_target[kb[found], ke[found]] = best[found]
    kind_e[...] = np.where(keep, ATTACK, sim.default_enemy_kind)
    target_e[...] = np.where(keep, new_target, 0)
    if sim._has_heal and sim.is_healer[nA:].any():
        _enemy_healers(sim)


HEAL, MOVE, IDLE = 3, 1, 0  # same values as in depp_envs.battle.engine.sim
HEAL_ACQUIRE = 5.0  # E10: heal targets within 5 + radii
HEALER_STAND = 1.0  # E10: a healer without a target stands within 1.0 of its side's centroid


def _enemy_healers(sim: BattleSim) -> None:
    """E10: enemy Medivacs heal the lowest-HP-fraction damaged Biological ally in range (ties:
    nearest, then lowest slot), keep it until full, dead or out of range; else follow the centroid."""
    nA, U = sim.n_agents, sim.n_units
    healers = nA + np.flatnonzero(sim.is_healer[nA:])
    others = np.arange(nA, U)
    alive = sim.alive
    for h in healers:  # at most one enemy Medivac per SMAC map
        hx, hy = sim.x[:, h : h + 1], sim.y[:, h : h + 1]
        ox, oy = sim.x[:, nA:], sim.y[:, nA:]
        d2 = (ox - hx) ** 2 + (oy - hy) ** 2
        lim = HEAL_ACQUIRE + sim.radius[h] + sim.radius[nA:]
        frac = sim.hp[:, nA:] / sim.hp_max[nA:]
        cand = alive[:, nA:] & sim.heal_ok[h, nA:][None, :] & (frac < 1.0) & (d2 <= lim * lim)
        cur = sim.order_target[:, h] - nA
        cur_safe = np.clip(cur, 0, U - nA - 1)
        rows = np.arange(sim.num_envs)
        keep = (sim.order_kind[:, h] == HEAL) & (cur >= 0) & cand[rows, cur_safe] & alive[:, h]
        minf = np.where(cand, frac, np.inf).min(axis=1, keepdims=True)
        best = np.where(cand & (frac == minf), d2, np.inf).argmin(axis=1)
        found = cand.any(axis=1)
        new_t = np.where(keep, cur_safe, best)
        has = keep | found
        # without a target: toward the centroid of the side's alive non-healer units
        body = alive[:, nA:] & ~sim.is_healer[None, nA:]
        n = np.maximum(body.sum(axis=1), 1)
        cx = (ox * body).sum(axis=1) / n
        cy = (oy * body).sum(axis=1) / n
        far = (sim.x[:, h] - cx) ** 2 + (sim.y[:, h] - cy) ** 2 > HEALER_STAND**2
        sim.order_kind[:, h] = np.where(has, HEAL, np.where(far & body.any(axis=1), MOVE, IDLE))
        sim.order_target[:, h] = np.where(has, others[new_t], 0)
        sim.goal_x[:, h] = np.where(has, sim.goal_x[:, h], cx)
        sim.goal_y[:, h] = np.where(has, sim.goal_y[:, h], cy)


def _attack_colossi(sim: BattleSim) -> None:
    """E7: every enemy attacks the nearest alive ally cliff-walker (Euclidean; ties: lowest slot)."""
    nA = sim.n_agents
    alive = sim.alive
    kind_e = sim.order_kind[:, nA:]
    target_e = sim.order_target[:, nA:]
    flat_t = sim._row_offset + target_e
    keep = (kind_e == ATTACK) & alive.ravel()[flat_t]
    need = alive[:, nA:] & ~keep
    if not need.any():
        return
    colossus = sim.mobility[:nA] == 1  # CLIFF_WALKER
    kb, ke = np.nonzero(need)
    ddx = sim.x[kb, :nA] - sim.x[kb, nA + ke][:, None]
    ddy = sim.y[kb, :nA] - sim.y[kb, nA + ke][:, None]
    ok = colossus[None, :] & alive[kb, :nA] & sim.can_target[nA + ke, :nA]
    found = ok.any(axis=1)
    best = np.where(ok, ddx * ddx + ddy * ddy, np.inf).argmin(axis=1)
    kind_e[kb[found], ke[found]] = ATTACK
    target_e[kb[found], ke[found]] = best[found]
