"""The compiled kernels of Discrete Predator-Prey (numba): the one implementation of its rules.

- :func:`step_copies` is one step of every copy (docs/reference/discrete_pp.md §5: predator class
  marks, the predators' moves in a random order, the prey turns in a random order with capture,
  freezing and miscapture);
- :func:`write_views` writes observations, state and available actions straight from the entity
  positions (a zeroed window plus one write per visible entity).

Compiled code is cached on disk next to this file (``cache=True``) when the folder is writable.
"""

from __future__ import annotations

import numba
import numpy as np

# Settings travel to the kernels as one-element structured arrays: named fields, and an array, which
# numba's parallel wrappers can pass on (they refuse tuples).
STEP_SETTINGS = np.dtype(
    [
        ("row_width", np.int64),  # cells of a padded grid row
        ("agent_draws", np.int64),  # uniforms of the predators' order (1 from the permutation table, else N)
        ("first_direction_draw", np.int64),
        ("first_rest_draw", np.int64),
        ("dead_offset", np.int64),  # outcome-table offset of a dead prey
        ("capture_action", np.bool_),
        ("capture_freezes", np.bool_),
        ("remove_frozen", np.bool_),
        ("rest_enabled", np.bool_),
        ("freeze_class", np.int64),  # the class an adjacent predator must have to freeze (catcher or predator)
        ("freeze_to", np.int64),  # the class a frozen predator's cell takes
        ("capture_terminal", np.bool_),
        ("reward_time", np.float64),
        ("reward_collision", np.float64),
    ]
)
VIEW_SETTINGS = np.dtype(
    [
        ("row_width", np.int64),
        ("pad_rows", np.int64),
        ("pad_cols", np.int64),
        ("radius_rows", np.int64),  # observation window radii
        ("radius_cols", np.int64),
        ("remove_frozen", np.bool_),
        ("has_catch", np.bool_),
        ("height", np.int64),
        ("width", np.int64),
    ]
)


def settings(dtype: np.dtype, **values: object) -> np.ndarray:
    """A one-element array of ``dtype`` (``STEP_SETTINGS`` or ``VIEW_SETTINGS``) holding every field."""
    if set(values) != set(dtype.names):
        raise ValueError(f"settings: expected the fields {dtype.names}, got {sorted(values)}")
    out = np.zeros(1, dtype=dtype)
    for name, value in values.items():
        out[0][name] = value
    return out


def _step_copies(
    actions: np.ndarray,
    u: np.ndarray,
    cls: np.ndarray,
    pos: np.ndarray,
    active: np.ndarray,
    active_count: np.ndarray,
    frozen_at: np.ndarray,
    prey_pos: np.ndarray,
    prey_last: np.ndarray,
    prey_alive: np.ndarray,
    prey_offset: np.ndarray,
    prey_left: np.ndarray,
    caught_total: np.ndarray,
    misc_total: np.ndarray,
    park: np.ndarray,
    prey_park: np.ndarray,
    outcomes: np.ndarray,
    outcome_reward: np.ndarray,
    outcome_misc: np.ndarray,
    agent_perms: np.ndarray,
    prey_perms: np.ndarray,
    displacement: np.ndarray,
    agent_class: np.ndarray,
    rest_p: np.ndarray,
    step_settings: np.ndarray,
    reward: np.ndarray,
    caught_step: np.ndarray,
    terminated: np.ndarray,
    first: int,
    last: int,
) -> None:
    """One step of copies ``first .. last - 1``; writes ``reward``, ``caught_step`` and ``terminated`` and updates the world in place.

    A copy terminates when no prey is left, no predator is active, or (capture_terminal) it caught
    a prey this step.
    """
    B, N = pos.shape
    P = prey_pos.shape[1]
    st = step_settings[0]  # STEP_SETTINGS
    wp, a_draws, d0, r0 = st.row_width, st.agent_draws, st.first_direction_draw, st.first_rest_draw
    dead_offset, capture_action, freezes = st.dead_offset, st.capture_action, st.capture_freezes
    remove_frozen, rest_enabled, capture_terminal = st.remove_frozen, st.rest_enabled, st.capture_terminal
    freeze_class, freeze_to = st.freeze_class, st.freeze_to
    reward_time, reward_collision = st.reward_time, st.reward_collision
    n_agent_perms = agent_perms.shape[0]
    n_prey_perms = prey_perms.shape[0]
    order = np.empty(N, dtype=np.int64)
    prey_order = np.empty(P, dtype=np.int64)
    caught_j = np.empty(P, dtype=np.int64)
    caught_q = np.empty(P, dtype=np.int64)
    hits = np.empty(4 * P, dtype=np.int64)
    for b in range(first, last):
        if capture_action:
            for i in range(N):
                if active[b, i]:
                    cls[pos[b, i]] = agent_class[actions[b, i]]
        if n_agent_perms > 0:
            row_index = int(u[b, 0] * n_agent_perms)
            for i in range(N):
                order[i] = agent_perms[row_index, i]
        else:
            order[:] = np.argsort(u[b, 0:N], kind="mergesort")
        moved = 0
        for k in range(N):
            i = order[k]
            p = pos[b, i]
            t = p + displacement[actions[b, i]]
            if cls[t] == 0:
                cls[p] = 0
                cls[t] = 2
                pos[b, i] = t
                moved += 1
        if n_prey_perms > 0:
            row_index = int(u[b, a_draws] * n_prey_perms)
            for k in range(P):
                prey_order[k] = prey_perms[row_index, k]
        else:
            prey_order[:] = np.argsort(u[b, a_draws : a_draws + P], kind="mergesort")
        r = 0.0
        n_misc = 0
        n_caught = 0
        n_hits = 0
        for k in range(P):
            j = prey_order[k]
            q = prey_pos[b, j]
            draw = int(u[b, d0 + k] * 12)
            if rest_enabled and u[b, r0 + k] < rest_p[j]:
                draw = 12
            key = cls[q + 1] + 4 * cls[q + wp] + 16 * cls[q - 1] + 64 * cls[q - wp]
            column = prey_offset[b, j] + (draw << 8) + key
            new = q + outcomes[2, column]
            cls[q] = outcomes[0, column]
            cls[new] = outcomes[1, column]
            outcome = outcomes[4, column]
            r += outcome_reward[outcome]
            n_misc += outcome_misc[outcome]
            if outcomes[3, column] != 0:
                caught_j[n_caught] = j
                caught_q[n_caught] = q
                n_caught += 1
                if freezes:
                    for nb in (q + 1, q + wp, q - 1, q - wp):
                        if cls[nb] == freeze_class:
                            cls[nb] = freeze_to
                            hits[n_hits] = nb
                            n_hits += 1
            else:
                prey_pos[b, j] = new
        if reward_time != 0.0:
            r += reward_time
        if reward_collision != 0.0:
            r += reward_collision * (active_count[b] - moved)
        reward[b] = r
        misc_total[b] += n_misc
        caught_step[b] = n_caught
        if n_caught:
            for c in range(n_caught):
                j = caught_j[c]
                prey_pos[b, j] = prey_park[b]
                prey_last[b, j] = caught_q[c]
                prey_alive[b, j] = False
                prey_offset[b, j] = dead_offset
            caught_total[b] += n_caught
            prey_left[b] -= n_caught
            for i in range(N):
                if not active[b, i]:
                    continue
                for h in range(n_hits):
                    if hits[h] == pos[b, i]:
                        active[b, i] = False
                        active_count[b] -= 1
                        frozen_at[b, i] = pos[b, i]
                        if remove_frozen:
                            pos[b, i] = park[b]
                        break
        terminated[b] = prey_left[b] == 0 or active_count[b] == 0 or (capture_terminal and n_caught > 0)


def _write_views(
    copies: np.ndarray,
    pos: np.ndarray,
    active: np.ndarray,
    frozen_at: np.ndarray,
    prey_pos: np.ndarray,
    prey_alive: np.ndarray,
    prey_channel: np.ndarray,
    base: np.ndarray,
    move_code: np.ndarray,
    avail_table: np.ndarray,
    image_cell: np.ndarray,
    view_settings: np.ndarray,
    obs: np.ndarray,
    state: np.ndarray,
    avail: np.ndarray,
    first: int,
    last: int,
) -> None:
    """Observations, state and availability of ``copies[first:last]``, written from the entity positions.

    ``obs`` is ``[B, N * wy * wx * 3]``, ``state`` ``[B, H * W * 3]`` and ``avail`` ``[B, N * A]``
    (flat rows, (row, col, channel) order). ``image_cell`` maps a cell's index in a copy's padded
    grid to its cell in the image below (no integer division in the loop).

    Per copy, the entities are set in a small zero-padded one-hot image of the world (the
    presence grid of that copy, kept hot in the cache); the state is its interior and every
    observation window is ``wy`` contiguous row copies out of it; then the set cells are cleared.
    """
    N = pos.shape[1]
    P = prey_pos.shape[1]
    vs = view_settings[0]  # VIEW_SETTINGS
    wp, py, px = vs.row_width, vs.pad_rows, vs.pad_cols
    ry, rx, remove_frozen, has_catch = vs.radius_rows, vs.radius_cols, vs.remove_frozen, vs.has_catch
    height, width = vs.height, vs.width
    wy, wx = 2 * ry + 1, 2 * rx + 1
    obs_dim = wy * wx * 3
    row_len = 3 * wx
    n_actions = avail_table.shape[1]
    gw = width + 2 * rx + 2  # image columns: the world, the window margin and one more for the catch test
    gh = height + 2 * ry + 2
    image = np.zeros(3 * gh * gw, dtype=np.float32)
    placed = np.empty(N + P, dtype=np.int64)
    origin = (ry + 1) * gw + rx + 1  # image cell of world cell (0, 0)
    for index in range(first, last):
        b = copies[index]
        offset = base[b]
        n_placed = 0
        for i in range(N):
            if active[b, i]:
                slot = 3 * image_cell[pos[b, i] - offset]
                image[slot] = 1.0
                placed[n_placed] = slot
                n_placed += 1
        for j in range(P):
            if prey_alive[b, j]:
                slot = 3 * image_cell[prey_pos[b, j] - offset] + prey_channel[j]
                image[slot] = 1.0
                placed[n_placed] = slot
                n_placed += 1
        # row copies with unsigned indices: numba then skips the negative-index check and vectorises them
        for r in range(height):
            source = np.uint64(3 * (origin + r * gw))
            target = np.uint64(3 * width * r)
            for k in range(np.uint64(3 * width)):
                state[b, target + k] = image[source + k]
        if not remove_frozen:
            for i in range(N):
                if not active[b, i]:
                    local = frozen_at[b, i] - offset - py * wp - px
                    state[b, ((local // wp) * width + local % wp) * 3] = 1.0
        for a in range(N):
            code = move_code[pos[b, a]]
            first = a * obs_dim
            if active[b, a] or not remove_frozen:
                centre = image_cell[pos[b, a] - offset]
                corner = 3 * (centre - ry * gw - rx)
                for i in range(wy):
                    source = np.uint64(corner + 3 * gw * i)
                    target = np.uint64(first + row_len * i)
                    for k in range(np.uint64(row_len)):
                        obs[b, target + k] = image[source + k]
                if has_catch:
                    for neighbour in (centre + 1, centre + gw, centre - 1, centre - gw):
                        if image[3 * neighbour + 1] + image[3 * neighbour + 2] > 0.0:
                            code += 1
                            break
                if not active[b, a]:
                    code = 0
            else:  # removed frozen predator: it sees nothing
                for k in range(obs_dim):
                    obs[b, first + k] = 0.0
            for k in range(n_actions):
                avail[b, a * n_actions + k] = avail_table[code, k]
        for k in range(n_placed):
            image[placed[k]] = 0.0
    return None


#: calls over fewer copies than this run in the calling thread only (see depp_envs.core.threads)
THREADED_MIN_COPIES = 256

# Big calls cut the copies into contiguous blocks run by several threads (depp_envs.core.threads:
# numba's own threads through the wrappers below, or Python threads in a forked child; the kernels
# release the GIL). Copies never share a cell of the buffers (each has its own region of the padded
# grids and its own rows), so the blocks are independent and the result is the one of a single
# call over all copies, bit for bit (tested).


def _step_copies_threaded(n_blocks: int, *args) -> None:
    """:func:`step_copies` over all copies (``args`` without ``first, last``), one block per thread."""
    n_copies = args[3].shape[0]  # pos [B, N]
    for k in numba.prange(n_blocks):
        step_copies(*args, k * n_copies // n_blocks, (k + 1) * n_copies // n_blocks)


def _write_views_threaded(n_blocks: int, *args) -> None:
    """:func:`write_views` over all listed copies (``args`` without ``first, last``), one block per thread."""
    n_copies = args[0].shape[0]  # copies
    for k in numba.prange(n_blocks):
        write_views(*args, k * n_copies // n_blocks, (k + 1) * n_copies // n_blocks)


step_copies = numba.njit(cache=True, nogil=True)(_step_copies)
write_views = numba.njit(cache=True, nogil=True)(_write_views)
step_copies_threaded = numba.njit(cache=True, nogil=True, parallel=True)(_step_copies_threaded)
write_views_threaded = numba.njit(cache=True, nogil=True, parallel=True)(_write_views_threaded)

__all__ = [
    "STEP_SETTINGS",
    "THREADED_MIN_COPIES",
    "VIEW_SETTINGS",
    "settings",
    "step_copies",
    "step_copies_threaded",
    "write_views",
    "write_views_threaded",
]
