"""The scripted enemy that replaces SC2's built-in AI (battle.md §5), vectorised over battles.

Every tick (phase P1), from the start-of-tick state, each alive enemy:

- keeps its target while it is valid and either within weapon reach or attacking this enemy
  (retaliation: an ally "attacks" an enemy iff its order is attack on that enemy, at any
  distance); a structure drops its target whenever it is out of reach (E4);
- without a target, acquires the nearest valid ally within its acquire range, or (mobile units
  only) any valid ally attacking it; ties go to the lowest slot (E5);
- with a target, behaves as attack(target); without, continues its attack-move to the map's point
  and stands there, still acquiring (E6).

The AI writes the enemies' orders into the engine's order arrays; movement and firing are then
the same code as for the agents' units.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from depp_envs.battle.sim import BattleSim

ATTACK = 2  # same value as depp_envs.battle.sim.ATTACK (imported lazily there)


def update_enemy_orders(sim: BattleSim) -> None:
    """P1: drop, keep or acquire each enemy's target and write the enemy orders."""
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
