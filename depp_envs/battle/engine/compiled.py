"""Compiled kernels of the battle engine (numba).

The hottest parts of a step in a profile of random play on 3m, 5m_vs_6m and 27m_vs_30m (the enemy
AI, the collision pairs, movement, weapons and the observation writer took about three quarters
of a step), as one compiled loop over the battles each:

- :func:`enemy_orders` is phase P1 for the standard enemy AI (docs/reference/battle.md §5 E4-E6): keep or drop
  each enemy's target, else acquire the nearest valid ally (ties: lowest slot), write the orders;
  the counterpart of :func:`depp_envs.battle.engine.enemy_ai.update_enemy_orders` (healers and the
  ``attack_colossi`` order stay in numpy);
- :func:`move_rect` is phases P2-P3 (§4.4) when every mobile unit is a ground unit and the
  walkable cells form a rectangle (the open-field maps); walls, cliffs and air units stay numpy;
- :func:`collision_displacements` is the pair part of phase P4 (§4.5): the same float32 candidate
  test as ``BattleSim._candidates_dense``, the float64 exact test and the Jacobi displacement of
  every unit, summed over its partners in ascending slot order, the order in which
  ``np.bincount`` sums them in the numpy kernel, then (rectangular maps) the terrain step;
- :func:`weapons_single` is phases P5-P6 (§3.2, §3.5) on maps without Colossus or Baneling:
  cooldowns, firing with the counter-based jitter and the damage in canonical order;
- :func:`write_features` is ``FeatureBuilder.write`` (§7.3-§7.5) without the pathing-grid and
  terrain-height features, ``obs_instead_of_state`` and ally healers (those keep to numpy).

All do the same float operations in the same order as the numpy kernel (clamps written so that
ties pick the operand numpy's ``maximum``/``minimum`` pick), so the trajectories are bitwise
identical (tests/battle/test_battle_kernels.py). Compiled code is cached on disk next to this
file (``cache=True``) when the folder is writable.
"""

from __future__ import annotations

import numba
import numpy as np

from depp_envs.core import threads

# order kinds, as in depp_envs.battle.engine.sim
_IDLE, _MOVE, _ATTACK, _HEAL, _ATTACK_MOVE = 0, 1, 2, 3, 4
_MAP_EDGE = 32.0 - 1e-6  # terrain.MAP_SIZE - terrain._EPS_EDGE


def _move_rect(
    x: np.ndarray,
    y: np.ndarray,
    alive: np.ndarray,
    kind: np.ndarray,
    target: np.ndarray,
    goal_x: np.ndarray,
    goal_y: np.ndarray,
    mobile: np.ndarray,
    reach_base: np.ndarray,
    radius: np.ndarray,
    step_length: np.ndarray,
    rect: np.ndarray,
    has_heal: bool,
    first: int,
    last: int,
) -> None:
    """P2-P3 on maps whose mobile units are all ground units on a rectangle of walkable cells.

    Per unit, from the start-of-phase positions: steer at the target (out of reach) or the goal,
    the goal replaced by the nearest walkable cell centre when outside the rectangle, arrive at it
    within one step (a finished move becomes idle), then keep the new point if walkable, else
    slide along x, then y, else stay (docs/reference/battle.md §4.4). ``rect`` is (cx0, cx1 + 1, cy0, cy1 + 1).
    Clamps are written ``a if a > b else b`` (max) and ``a if a < b else b`` (min): numpy's
    ``maximum``/``minimum`` return the second argument on ties, which fixes the sign of a zero.
    """
    B, U = x.shape
    n_units = np.uint64(U)
    x0, x1, y0, y1 = rect[0], rect[1], rect[2], rect[3]
    cx0, cx1, cy0, cy1 = rect[0], rect[1] - 1.0, rect[2], rect[3] - 1.0
    nxs = np.empty(U)
    nys = np.empty(U)
    for b in range(first, last):
        for u in range(n_units):
            px = x[b, u]
            py = y[b, u]
            nxs[u] = px
            nys[u] = py
            if not (alive[b, u] and mobile[u]):
                continue
            k = kind[b, u]
            has_target = k == _ATTACK or (has_heal and k == _HEAL)
            goal_kind = (k == _MOVE) | (k == _ATTACK_MOVE)
            if has_target:
                t = np.uint64(target[b, u])
                qx = x[b, t]
                qy = y[b, t]
                reach = reach_base[u] + radius[t]
                dx = qx - px
                dy = qy - py
                if dx * dx + dy * dy <= reach * reach:
                    continue
            elif goal_kind:
                qx = goal_x[b, u]
                qy = goal_y[b, u]
            else:
                continue
            if qx < x0 or qx >= x1 or qy < y0 or qy >= y1:  # the goal's cell is off the rectangle
                ox = qx if qx > 0.0 else 0.0
                ox = ox if ox < _MAP_EDGE else _MAP_EDGE
                oy = qy if qy > 0.0 else 0.0
                oy = oy if oy < _MAP_EDGE else _MAP_EDGE
                if ox < x0 or ox >= x1 or oy < y0 or oy >= y1:
                    fx = np.floor(ox)
                    fx = fx if fx > cx0 else cx0
                    ox = (fx if fx < cx1 else cx1) + 0.5
                    fy = np.floor(oy)
                    fy = fy if fy > cy0 else cy0
                    oy = (fy if fy < cy1 else cy1) + 0.5
                qx = ox
                qy = oy
            vx = qx - px
            vy = qy - py
            dist = np.sqrt(vx * vx + vy * vy)
            step = step_length[u]
            scale = (step / (dist if dist > 1e-9 else 1e-9)) * (1.0 if dist > 1e-9 else 0.0)
            if goal_kind and dist <= step:
                nxs[u] = qx
                nys[u] = qy
                if k == _MOVE:
                    kind[b, u] = _IDLE
            else:
                nxs[u] = px + vx * scale
                nys[u] = py + vy * scale
        for u in range(n_units):
            nx = nxs[u]
            ny = nys[u]
            px = x[b, u]
            py = y[b, u]
            if nx >= x0 and nx < x1 and ny >= y0 and ny < y1:
                x[b, u] = nx
                y[b, u] = ny
                continue
            ok_x = nx >= x0 and nx < x1 and py >= y0 and py < y1
            ok_y = px >= x0 and px < x1 and ny >= y0 and ny < y1
            if ok_x:
                x[b, u] = nx
            elif ok_y:
                y[b, u] = ny


def _enemy_orders(
    x: np.ndarray,
    y: np.ndarray,
    alive: np.ndarray,
    kind: np.ndarray,
    target: np.ndarray,
    n_agents: int,
    can_target: np.ndarray,
    reach_base: np.ndarray,
    radius: np.ndarray,
    mobile: np.ndarray,
    acquire_limit2: np.ndarray,
    default_kind: np.ndarray,
    first: int,
    last: int,
) -> None:
    """P1 (E4-E6) for every battle: rewrite ``kind`` and ``target`` of the enemy slots in place.

    Only ally orders and positions are read besides each enemy's own order, so updating the enemies
    one by one gives the same result as the numpy kernel's simultaneous update.
    """
    B, U = x.shape
    nA = np.uint64(n_agents)
    n_units = np.uint64(U)
    for b in range(first, last):
        for e in range(nA, n_units):
            ke = e - nA
            if not alive[b, e]:
                kind[b, e] = default_kind[ke]
                target[b, e] = 0
                continue
            ex = x[b, e]
            ey = y[b, e]
            # E4: keep the current target if valid and in reach, or (mobile) if it attacks this enemy
            keep = False
            if kind[b, e] == _ATTACK:
                t = np.uint64(target[b, e])
                if alive[b, t] and can_target[e, t]:
                    dx = x[b, t] - ex
                    dy = y[b, t] - ey
                    reach = reach_base[e] + radius[t]
                    in_reach = dx * dx + dy * dy <= reach * reach
                    keep = in_reach or (mobile[e] and kind[b, t] == _ATTACK and target[b, t] == np.int64(e))
            if keep:
                kind[b, e] = _ATTACK
                continue
            # E5: the nearest valid ally within the acquire limit or (mobile) attacking this enemy
            found = False
            best = np.uint64(0)
            best_d2 = np.inf
            for a in range(nA):
                if not (alive[b, a] and can_target[e, a]):
                    continue
                dx = x[b, a] - ex
                dy = y[b, a] - ey
                d2 = dx * dx + dy * dy
                cand = d2 <= acquire_limit2[ke, a]
                if not cand and mobile[e]:
                    cand = kind[b, a] == _ATTACK and target[b, a] == np.int64(e)
                if cand and (not found or d2 < best_d2):
                    found = True
                    best = a
                    best_d2 = d2
            if found:
                kind[b, e] = _ATTACK
                target[b, e] = np.int64(best)
            else:
                kind[b, e] = default_kind[ke]
                target[b, e] = 0


def _collision_displacements(
    x: np.ndarray,
    y: np.ndarray,
    alive: np.ndarray,
    candidate_r2: np.ndarray,
    rsum2: np.ndarray,
    rsum: np.ndarray,
    push_weight: np.ndarray,
    degenerate_nx: np.ndarray,
    degenerate_ny: np.ndarray,
    disp_x: np.ndarray,
    disp_y: np.ndarray,
    rect: np.ndarray,
    apply_rect: bool,
    first: int,
    last: int,
) -> int:
    """P4 pairs: write every unit's push-apart displacement; returns the number of overlapping pairs.

    Per pair (i, j) of alive units: the float32 candidate test of the numpy kernel on coordinates
    shifted by -16, then the float64 test ``d2 < (r_i + r_j)^2`` and the displacement
    ``w_ij (r_i + r_j - d) n_ij``; each unit's sum runs over j ascending, starting from 0.0.
    With ``apply_rect`` (ground units on the rectangle of cells ``rect``, see :func:`move_rect`) and
    at least one pair, the terrain step is applied here too (every unit, as the numpy kernel does).
    """
    B, U = x.shape
    n_units = np.uint64(U)
    count = 0
    fx = np.empty(U, dtype=np.float32)
    fy = np.empty(U, dtype=np.float32)
    hit = np.empty(U, dtype=np.bool_)
    for b in range(first, last):
        for j in range(n_units):
            fx[j] = np.float32(x[b, j] - 16.0)
            fy[j] = np.float32(y[b, j] - 16.0)
        for i in range(n_units):
            sx = 0.0
            sy = 0.0
            if alive[b, i]:
                xi = x[b, i]
                yi = y[b, i]
                fxi = fx[i]
                fyi = fy[i]
                n_hit = 0
                for j in range(n_units):  # branch-free float32 test (vectorised)
                    fdx = fxi - fx[j]
                    fdy = fyi - fy[j]
                    h = fdx * fdx + fdy * fdy < candidate_r2[i, j]
                    hit[j] = h
                    n_hit += h
                if n_hit:
                    for j in range(n_units):
                        if not (hit[j] and alive[b, j]):
                            continue
                        ddx = xi - x[b, j]
                        ddy = yi - y[b, j]
                        d2 = ddx * ddx + ddy * ddy
                        if not (d2 < rsum2[i, j]):
                            continue
                        count += 1
                        dist = np.sqrt(d2)
                        amount = push_weight[i, j] * (rsum[i, j] - dist)
                        if dist < 1e-9:
                            nx = degenerate_nx[i, j]
                            ny = degenerate_ny[i, j]
                        else:
                            nx = ddx / dist
                            ny = ddy / dist
                        sx += amount * nx
                        sy += amount * ny
            disp_x[b, i] = sx
            disp_y[b, i] = sy
    if apply_rect and count:  # the terrain step of a rectangle of cells, as in _move_rect
        x0, x1, y0, y1 = rect[0], rect[1], rect[2], rect[3]
        for b in range(first, last):
            for i in range(n_units):
                px = x[b, i]
                py = y[b, i]
                nx = px + disp_x[b, i]
                ny = py + disp_y[b, i]
                if nx >= x0 and nx < x1 and ny >= y0 and ny < y1:
                    x[b, i] = nx
                    y[b, i] = ny
                elif nx >= x0 and nx < x1 and py >= y0 and py < y1:
                    x[b, i] = nx
                elif px >= x0 and px < x1 and ny >= y0 and ny < y1:
                    y[b, i] = ny
    return count


_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)


def _weapons_single(
    x: np.ndarray,
    y: np.ndarray,
    alive: np.ndarray,
    kind: np.ndarray,
    target: np.ndarray,
    cooldown: np.ndarray,
    attack_count: np.ndarray,
    fired_target: np.ndarray,
    hp: np.ndarray,
    shield: np.ndarray,
    last_hit: np.ndarray,
    tick_count: np.ndarray,
    episode_key: np.ndarray,
    reach_base: np.ndarray,
    radius: np.ndarray,
    cooldown_period: np.ndarray,
    hits: np.ndarray,
    raw_damage: np.ndarray,
    armor: np.ndarray,
    jitter: bool,
) -> None:
    """P5-P6 with single-target weapons only (no Colossus, no Baneling): ``BattleSim._weapons``.

    Cooldowns tick down, units with an attack order, a ready weapon and the target in reach fire
    (period plus SC2's jitter from the counter-based uniforms of §8.2), then every battle's hits
    are applied in the canonical order (target slot, then attacker slot, hit 1 before hit 2) with
    the shield left before each hit computed exactly as ``BattleSim.apply_hits`` computes it: from
    one running sum of the raw damage over all battles' sorted hits (``np.cumsum``), minus the
    raw damage, minus that value at the first hit on the same target.
    """
    B, U = x.shape
    n_units = np.uint64(U)
    hit_t = np.empty(2 * U, dtype=np.int64)
    hit_raw = np.empty(2 * U)
    running = 0.0
    for b in range(B):
        n = 0
        for a in range(n_units):
            if not alive[b, a]:
                continue
            c = cooldown[b, a] - 1.0
            cooldown[b, a] = c
            if kind[b, a] != _ATTACK:
                continue
            t = np.uint64(target[b, a])
            dx = x[b, t] - x[b, a]
            dy = y[b, t] - y[b, a]
            reach = reach_base[a] + radius[t]
            if not (c <= 1e-6 and dx * dx + dy * dy <= reach * reach):
                continue
            period = (c if c > -1.0 else 0.0) + cooldown_period[a]
            if jitter:
                z = episode_key[b] + _GOLDEN * ((np.uint64(a) << np.uint64(32)) + np.uint64(attack_count[b, a]) + np.uint64(1))
                z = (z ^ (z >> np.uint64(30))) * _MIX1
                z = (z ^ (z >> np.uint64(27))) * _MIX2
                z = z ^ (z >> np.uint64(31))
                u = np.float64(z >> np.uint64(11)) * (1.0 / 9007199254740992.0)
                period += -1.0 + 3.0 * u
            cooldown[b, a] = period
            attack_count[b, a] += 1
            fired_target[b, a] = np.int64(t)
            raw = raw_damage[a, t]
            for _ in range(hits[a]):
                # stable insertion by target slot (attackers arrive in slot order)
                k = n
                while k > 0 and hit_t[k - 1] > np.int64(t):
                    hit_t[k] = hit_t[k - 1]
                    hit_raw[k] = hit_raw[k - 1]
                    k -= 1
                hit_t[k] = np.int64(t)
                hit_raw[k] = raw
                n += 1
        if n == 0:
            continue
        start_before = 0.0
        s0 = 0.0
        for k in range(n):
            tt = hit_t[k]
            r = hit_raw[k]
            running += r
            before = running - r
            if k == 0 or tt != hit_t[k - 1]:
                start_before = before
                s0 = shield[b, tt]
            v = s0 - (before - start_before)
            s_before = v if v > 0.0 else 0.0
            if s_before >= r:
                hp_loss = 0.0
            elif s_before > 0.0:
                v = r - s_before - armor[tt]
                hp_loss = v if v > 0.0 else 0.0
            else:
                v = r - armor[tt]
                hp_loss = v if v > 0.5 else 0.5
            hp[b, tt] -= hp_loss
            shield[b, tt] -= s_before if s_before < r else r
            last_hit[b, tt] = tick_count[b]


def _write_features(
    x: np.ndarray,
    y: np.ndarray,
    alive: np.ndarray,
    hp: np.ndarray,
    shield: np.ndarray,
    cooldown: np.ndarray,
    energy: np.ndarray,
    last_action: np.ndarray,
    steps: np.ndarray,
    hp_max: np.ndarray,
    shield_max: np.ndarray,
    type_bits: np.ndarray,
    cd_norm: np.ndarray,
    uses_energy: np.ndarray,
    pathing_pad: np.ndarray,
    ints: np.ndarray,
    half_move: float,
    rows: np.ndarray,
    obs: np.ndarray,
    state: np.ndarray,
    avail: np.ndarray,
    alive_out: np.ndarray,
    first: int,
    last: int,
) -> None:
    """Masks, observations, states and agent liveness of the battles ``rows`` (docs/reference/battle.md §7.3-§7.5).

    The flag combinations without pathing grid, terrain height, obs_instead_of_state and healers.
    ``ints``: n_agents, obs_all_health, own health block, ally Protoss, enemy Protoss, obs_last_action,
    obs_timestep_number, state_last_action, state_timestep_number, episode_limit. Every value is
    the float64 expression of ``FeatureBuilder.write`` (a bool factor as 1.0 / 0.0) rounded once to
    float32, as numpy's assignment into the float32 buffers rounds it.
    """
    U = x.shape[1]
    nA = ints[0]
    nE = U - nA
    all_h, own_h, sa, se = ints[1] != 0, ints[2] != 0, ints[3] != 0, ints[4] != 0
    obs_la, obs_ts, state_la, state_ts = ints[5] != 0, ints[6] != 0, ints[7] != 0, ints[8] != 0
    limit = float(ints[9])
    tb = type_bits.shape[1]
    n_act = avail.shape[2]
    er = 4 + tb + (1 + int(se)) * int(all_h)
    ar = 4 + tb + (1 + int(sa)) * int(all_h) + n_act * int(obs_la)
    inv_sight = 1.0 / 9.0
    side = 34
    health = np.empty(U)
    shield_frac = np.empty(U)
    for r_b in range(first, last):
        b = rows[r_b]
        for u in range(U):
            health[u] = hp[b, u] / hp_max[u]
            shield_frac[u] = shield[b, u] / shield_max[u]
        ts = steps[b] / limit
        for i in range(nA):
            me = alive[b, i]
            fme = 1.0 if me else 0.0
            alive_out[b, i] = me
            ax = x[b, i]
            ay = y[b, i]
            # ---- available actions
            av = avail[b, i]
            av[0] = not me
            av[1] = me
            cxi = np.int64(np.floor(ax))
            cyi = np.int64(np.floor(ay))
            for d in range(4):
                if d == 0:
                    qx, qy = cxi, np.int64(np.floor(ay + half_move))
                elif d == 1:
                    qx, qy = cxi, np.int64(np.floor(ay - half_move))
                elif d == 2:
                    qx, qy = np.int64(np.floor(ax + half_move)), cyi
                else:
                    qx, qy = np.int64(np.floor(ax - half_move)), cyi
                qx = min(max(qx, -1), 32)
                qy = min(max(qy, -1), 32)
                av[2 + d] = pathing_pad[(qy + 1) * side + qx + 1] and me
            o = obs[b, i]
            o[:] = 0.0
            for d in range(4):
                o[d] = 1.0 if av[2 + d] else 0.0
            col = 4
            # ---- enemy rows
            for e in range(nE):
                u = nA + e
                dx = x[b, u] - ax
                dy = y[b, u] - ay
                dist = np.sqrt(dx * dx + dy * dy)
                live = alive[b, u] and me
                att = dist <= 6.0 and live
                av[6 + e] = att
                vis = 1.0 if (dist < 9.0 and live) else 0.0
                r = col + e * er
                o[r] = 1.0 if att else 0.0
                o[r + 1] = np.float32(dist * inv_sight * vis)
                o[r + 2] = np.float32(dx * inv_sight * vis)
                o[r + 3] = np.float32(dy * inv_sight * vis)
                k = r + 4
                if all_h:
                    o[k] = np.float32(health[u] * vis)
                    k += 1
                    if se:
                        o[k] = np.float32(shield_frac[u] * vis)
                        k += 1
                for t in range(tb):
                    o[k + t] = type_bits[u, t] * np.float32(vis)
            col += nE * er
            # ---- ally rows (the other allies in ascending slot order)
            m = 0
            for j in range(nA):
                if j == i:
                    continue
                dx = x[b, j] - ax
                dy = y[b, j] - ay
                dist = np.sqrt(dx * dx + dy * dy)
                vis = 1.0 if (dist < 9.0 and alive[b, j] and me) else 0.0
                r = col + m * ar
                m += 1
                o[r] = vis
                o[r + 1] = np.float32(dist * inv_sight * vis)
                o[r + 2] = np.float32(dx * inv_sight * vis)
                o[r + 3] = np.float32(dy * inv_sight * vis)
                k = r + 4
                if all_h:
                    o[k] = np.float32(health[j] * vis)
                    k += 1
                    if sa:
                        o[k] = np.float32(shield_frac[j] * vis)
                        k += 1
                for t in range(tb):
                    o[k + t] = type_bits[j, t] * np.float32(vis)
                k += tb
                if obs_la:
                    for a in range(n_act):
                        o[k + a] = last_action[b, j, a] * np.float32(vis)
            col += (nA - 1) * ar
            # ---- own block
            if own_h:
                o[col] = np.float32(health[i])
                col += 1
                if sa:
                    o[col] = np.float32(shield_frac[i])
                    col += 1
            for t in range(tb):
                o[col + t] = type_bits[i, t] * np.float32(fme)
            col += tb
            if obs_ts:
                o[col + 1] = np.float32(ts * fme)
        # ---- state
        st = state[b]
        st[:] = 0.0
        w = 4 + int(sa) + tb
        for i in range(nA):
            fa = 1.0 if alive[b, i] else 0.0
            r = i * w
            st[r] = np.float32(health[i])
            c = cooldown[b, i]
            cd = energy[b, i] / 200.0 if uses_energy[i] else (c if c > 0.0 else 0.0) / cd_norm[i]
            st[r + 1] = np.float32(cd * fa)
            st[r + 2] = np.float32((x[b, i] - 16.0) / 32.0 * fa)
            st[r + 3] = np.float32((y[b, i] - 16.0) / 32.0 * fa)
            if sa:
                st[r + 4] = np.float32(shield_frac[i])
            for t in range(tb):
                st[r + 4 + int(sa) + t] = type_bits[i, t] * np.float32(fa)
        off = nA * w
        we = 3 + int(se) + tb
        for e in range(nE):
            u = nA + e
            fa = 1.0 if alive[b, u] else 0.0
            r = off + e * we
            st[r] = np.float32(health[u])
            st[r + 1] = np.float32((x[b, u] - 16.0) / 32.0 * fa)
            st[r + 2] = np.float32((y[b, u] - 16.0) / 32.0 * fa)
            if se:
                st[r + 3] = np.float32(shield_frac[u])
            for t in range(tb):
                st[r + 3 + int(se) + t] = type_bits[u, t] * np.float32(fa)
        off += nE * we
        if state_la:
            for i in range(nA):
                for a in range(n_act):
                    st[off + i * n_act + a] = last_action[b, i, a]
            off += nA * n_act
        if state_ts:
            st[off] = np.float32(ts)


def _deaths_and_regeneration(
    alive: np.ndarray,
    hp: np.ndarray,
    shield: np.ndarray,
    kind: np.ndarray,
    target: np.ndarray,
    energy: np.ndarray,
    last_hit: np.ndarray,
    tick_count: np.ndarray,
    has_shield: np.ndarray,
    shield_max: np.ndarray,
    zerg_regen: np.ndarray,
    hp_max: np.ndarray,
    has_energy: np.ndarray,
    energy_rate: np.ndarray,
    energy_max: np.ndarray,
    regen_shield: bool,
    regen_zerg: bool,
    regen_energy: bool,
    shield_delay: int,
    shield_rate: float,
    zerg_rate: float,
) -> None:
    """P7 and P8 of ``BattleSim._deaths`` / ``_regenerate`` (maps without Banelings), the same
    operations on the same values; per-unit constants are ``[U]``."""
    B, U = alive.shape
    any_dead = False
    for b in range(B):
        for u in range(U):
            if alive[b, u] and hp[b, u] <= 0.0:
                any_dead = True
    if any_dead:  # as the numpy phase, orders on dead targets end only on a tick with a death
        for b in range(B):
            for u in range(U):
                if alive[b, u] and hp[b, u] <= 0.0:
                    alive[b, u] = False
                    hp[b, u] = 0.0
                    shield[b, u] = 0.0
        for b in range(B):
            for u in range(U):
                k = kind[b, u]
                if k in (_ATTACK, _HEAL) and not alive[b, target[b, u]]:
                    kind[b, u] = _IDLE
    for b in range(B):
        t = tick_count[b]
        for u in range(U):
            if not alive[b, u]:
                continue
            if regen_shield and has_shield[u] and t - last_hit[b, u] >= shield_delay and shield[b, u] < shield_max[u]:
                shield[b, u] = min(shield[b, u] + shield_rate, shield_max[u])
            if regen_zerg and zerg_regen[u]:
                hp[b, u] = min(hp[b, u] + zerg_rate, hp_max[u])
            if regen_energy and has_energy[u]:
                energy[b, u] = min(energy[b, u] + energy_rate[u], energy_max[u])


#: a call is split over several threads (depp_envs.core.threads) from this many units in the
#: battles it covers (battles x units per battle) on: below it the hand-off costs more than it saves
THREADED_MIN_UNITS = 4096


def _min_battles(n_units: int) -> int:
    return max(2, -(-THREADED_MIN_UNITS // max(n_units, 1)))


def thread_blocks(n_battles: int, n_units: int) -> int:
    """Blocks (threads) for a kernel call over ``n_battles`` battles of ``n_units`` units."""
    return threads.blocks_for(n_battles, _min_battles(n_units))


# The kernels above work battle by battle over [first, last); big calls cut the battles into
# contiguous blocks run by several threads (depp_envs.core.threads: numba's own threads through
# the wrappers below, Python threads in a forked child; the kernels release the GIL). Battles never
# share a buffer row, so the blocks are independent and the results are those of one call over all
# battles, bit for bit (tested). _weapons_single is not split: its shields-before-hit values come
# from one running sum over all battles (numpy's cumsum order), which ties them together. One small
# wrapper per kernel: numba cannot take the kernel as an argument (first-class functions are
# experimental and are not cached on disk).

_enemy_orders_kernel = numba.njit(cache=True, nogil=True)(_enemy_orders)
_collision_kernel = numba.njit(cache=True, nogil=True)(_collision_displacements)
_move_rect_kernel = numba.njit(cache=True, nogil=True)(_move_rect)
_write_features_kernel = numba.njit(cache=True, nogil=True)(_write_features)
weapons_single = numba.njit(cache=True, nogil=True)(_weapons_single)

_deaths_regen_kernel = numba.njit(cache=True, nogil=True)(_deaths_and_regeneration)


@numba.njit(cache=True, nogil=True)
def _ticks_kernel(  # noqa: ANN202, D417
    n_ticks, enemy_args, move_args, collide, collision_args, weapon_args, regen_args, tick_count
):
    """``n_ticks`` ticks P1-P8 of ``BattleSim.tick`` in one call, for :func:`ticks`."""
    B = tick_count.shape[0]
    for _ in range(n_ticks):
        if enemy_args[0]:
            _enemy_orders_kernel(*enemy_args[1:], 0, B)
        _move_rect_kernel(*move_args, 0, B)
        if collide:
            _collision_kernel(*collision_args, 0, B)
        weapons_single(*weapon_args)
        _deaths_regen_kernel(*regen_args)
        for b in range(B):
            tick_count[b] += 1


@numba.njit(cache=True, nogil=True, parallel=True)
def _enemy_orders_threaded(n_blocks, *args):  # noqa: ANN001, ANN202
    n = args[0].shape[0]
    for k in numba.prange(n_blocks):
        _enemy_orders_kernel(*args, k * n // n_blocks, (k + 1) * n // n_blocks)


@numba.njit(cache=True, nogil=True, parallel=True)
def _collision_threaded(n_blocks, *args):  # noqa: ANN001, ANN202
    n = args[0].shape[0]
    total = 0
    for k in numba.prange(n_blocks):
        total += _collision_kernel(*args, k * n // n_blocks, (k + 1) * n // n_blocks)
    return total


@numba.njit(cache=True, nogil=True, parallel=True)
def _move_rect_threaded(n_blocks, *args):  # noqa: ANN001, ANN202
    n = args[0].shape[0]
    for k in numba.prange(n_blocks):
        _move_rect_kernel(*args, k * n // n_blocks, (k + 1) * n // n_blocks)


@numba.njit(cache=True, nogil=True, parallel=True)
def _write_features_threaded(n_blocks, *args):  # noqa: ANN001, ANN202
    n = args[17].shape[0]  # rows
    for k in numba.prange(n_blocks):
        _write_features_kernel(*args, k * n // n_blocks, (k + 1) * n // n_blocks)


def _split(kernel, native, n_battles: int, n_units: int, args: tuple) -> list:  # noqa: ANN001
    if n_battles * n_units < THREADED_MIN_UNITS:  # small calls (training collection at B = 8): one direct call
        return [kernel(*args, 0, n_battles)]
    return threads.run_kernel(kernel, native, n_battles, _min_battles(n_units), *args)


def enemy_orders(*args) -> None:  # noqa: ANN002
    """:func:`_enemy_orders` over every battle."""
    _split(_enemy_orders_kernel, _enemy_orders_threaded, args[0].shape[0], args[0].shape[1], args)


def collision_displacements(*args) -> int:  # noqa: ANN002
    """:func:`_collision_displacements` over every battle; the number of overlapping pairs."""
    return sum(_split(_collision_kernel, _collision_threaded, args[0].shape[0], args[0].shape[1], args))


def move_rect(*args) -> None:  # noqa: ANN002
    """:func:`_move_rect` over every battle."""
    _split(_move_rect_kernel, _move_rect_threaded, args[0].shape[0], args[0].shape[1], args)


def write_features(*args) -> None:  # noqa: ANN002
    """:func:`_write_features` over the battles ``rows`` (argument 17)."""
    _split(_write_features_kernel, _write_features_threaded, args[17].shape[0], args[0].shape[1], args)


def ticks(n_ticks: int, enemy_args: tuple, move_args: tuple, collide: bool, collision_args: tuple, weapon_args: tuple,
          regen_args: tuple, tick_count: np.ndarray) -> None:  # fmt: skip
    """``n_ticks`` whole ticks in one compiled call (``BattleSim.ticks``: small rectangular-map battles).

    ``enemy_args`` starts with whether the enemy AI runs; each tuple holds the arguments of the
    corresponding kernel above without the battle range; ``regen_args`` those of
    :func:`_deaths_and_regeneration`. The phases run in ``BattleSim.tick``'s order with the kernels
    it calls, so the trajectory is the same bit for bit (tested).
    """
    _ticks_kernel(n_ticks, enemy_args, move_args, collide, collision_args, weapon_args, regen_args, tick_count)
