"""Global path planning tables of docs/reference/battle.md §4.3, per traversable grid and mobility class.

For a 32 x 32 traversable grid (one mobility class of one map) this module builds, once per
process (cached by the grid's bytes):

- ``comp[c]``: the 8-connected component of each cell (-1 on untraversable cells); a diagonal move
  needs both orthogonally adjacent cells traversable;
- ``near[k, c]``: the traversable cell of component k whose centre is nearest to cell c's centre
  (ties: lowest cell index);
- per component, lazily on first use: the shortest-path costs ``D[g, c]`` (1 per orthogonal, sqrt 2
  per diagonal move), the next hop toward g (ties in the order E, N, W, S, NE, NW, SW, SE) and the
  waypoint ``W[g, c]``: the farthest cell along the next-hop chain from c to g such that every
  chain cell up to it is in line of sight of c (segment sampled every 0.1, both ends included).

The hot path only does fancy indexing into ``waypoint`` (a flat ``1024 * g + c`` int16 table).
"""

from __future__ import annotations

import math

import numpy as np

N_CELLS = 1024
SIDE = 32
#: neighbour order for next-hop ties (docs/reference/battle.md §4.3): E, N, W, S, NE, NW, SW, SE
DIRS = ((1, 0), (0, 1), (-1, 0), (0, -1), (1, 1), (-1, 1), (-1, -1), (1, -1))
COSTS = (1.0, 1.0, 1.0, 1.0, math.sqrt(2.0), math.sqrt(2.0), math.sqrt(2.0), math.sqrt(2.0))
LOS_STEP = 0.1

_CACHE: dict[bytes, PathTables] = {}


def path_tables(trav: np.ndarray) -> PathTables:
    """The (process-cached) tables of a [cy, cx] traversable grid."""
    key = np.ascontiguousarray(trav, dtype=bool).tobytes()
    tables = _CACHE.get(key)
    if tables is None:
        tables = _CACHE[key] = PathTables(trav)
    return tables


class PathTables:
    """Components, nearest cells, next hops and waypoints of one traversable grid (see module doc)."""

    def __init__(self, trav: np.ndarray) -> None:
        trav = np.asarray(trav, dtype=bool)
        self.trav = trav
        self.trav_flat = trav.ravel()
        pad = np.zeros((SIDE + 2, SIDE + 2), dtype=bool)
        pad[1:-1, 1:-1] = trav
        # legal[d, cy, cx]: the move from (cx, cy) in direction d stays on traversable cells
        legal = np.zeros((8, SIDE, SIDE), dtype=bool)
        for d, (dx, dy) in enumerate(DIRS):
            ok = trav & pad[1 + dy : SIDE + 1 + dy, 1 + dx : SIDE + 1 + dx]
            if dx and dy:
                ok &= pad[1 : SIDE + 1, 1 + dx : SIDE + 1 + dx] & pad[1 + dy : SIDE + 1 + dy, 1 : SIDE + 1]
            legal[d] = ok
        self.legal = legal
        cy, cx = np.divmod(np.arange(N_CELLS), SIDE)
        self._neighbour = np.stack([(cy + dy) * SIDE + (cx + dx) for dx, dy in DIRS])  # (8, 1024); only read where legal
        self._legal_flat = legal.reshape(8, N_CELLS)
        self.comp = self._components()
        self.n_comp = int(self.comp.max()) + 1 if (self.comp >= 0).any() else 0
        centres_x, centres_y = cx + 0.5, cy + 0.5
        self.near = np.zeros((max(self.n_comp, 1), N_CELLS), dtype=np.int64)
        for k in range(self.n_comp):
            cells = np.flatnonzero(self.comp == k)  # ascending: argmin picks the lowest index on ties
            d2 = (centres_x[cells][None, :] - centres_x[:, None]) ** 2 + (centres_y[cells][None, :] - centres_y[:, None]) ** 2
            self.near[k] = cells[np.argmin(d2, axis=1)]
        self.near_flat = self.near.ravel()
        self.comp_safe = np.where(self.comp >= 0, self.comp, 0)
        #: waypoint[1024 * g + c] (-1 until the component is built); distance[g, c] likewise (inf)
        self.waypoint = np.full(N_CELLS * N_CELLS, -1, dtype=np.int16)
        self.distance = np.full((N_CELLS, N_CELLS), np.inf, dtype=np.float32)  # diagnostics and tests
        self.next_hop = np.full((N_CELLS, N_CELLS), -1, dtype=np.int16)
        self.built = np.zeros(max(self.n_comp, 1), dtype=bool)

    def _components(self) -> np.ndarray:
        comp = np.full(N_CELLS, -1, dtype=np.int64)
        k = 0
        for start in np.flatnonzero(self.trav_flat):
            if comp[start] >= 0:
                continue
            comp[start] = k
            stack = [int(start)]
            while stack:
                c = stack.pop()
                for d in range(8):
                    if self._legal_flat[d, c]:
                        n = int(self._neighbour[d, c])
                        if comp[n] < 0:
                            comp[n] = k
                            stack.append(n)
            k += 1
        return comp

    # ------------------------------------------------------------------ per-component build
    def ensure(self, comps: np.ndarray) -> None:
        """Build the tables of every component in ``comps`` not built yet."""
        for k in np.unique(comps):
            if not self.built[k]:
                self._build(int(k))

    def _build(self, k: int) -> None:
        cells = np.flatnonzero(self.comp == k)
        G = cells.size
        # D[g, c] by Bellman-Ford relaxation on the padded grid, all goals of the component at once
        D = np.full((G, SIDE + 2, SIDE + 2), np.inf)
        gy, gx = np.divmod(cells, SIDE)
        D[np.arange(G), gy + 1, gx + 1] = 0.0
        inner = D[:, 1:-1, 1:-1]
        while True:
            before = inner.copy()
            for d, (dx, dy) in enumerate(DIRS):
                cand = D[:, 1 + dy : SIDE + 1 + dy, 1 + dx : SIDE + 1 + dx] + COSTS[d]
                np.minimum(inner, np.where(self.legal[d], cand, np.inf), out=inner)
            if np.array_equal(before, inner):
                break
        dist = inner.reshape(G, N_CELLS)
        # next hop: the legal neighbour minimising cost + D[g, n], first in DIRS order on ties
        score = np.full((8, G, N_CELLS), np.inf)
        for d in range(8):
            ok = self._legal_flat[d]
            nb = self._neighbour[d]
            score[d][:, ok] = COSTS[d] + dist[:, nb[ok]]
        hop = np.argmin(score, axis=0)
        nxt = self._neighbour[hop, np.arange(N_CELLS)[None, :]]
        nxt = np.where(np.isfinite(score.min(axis=0)), nxt, -1)
        nxt[np.arange(G), cells] = cells  # at the goal
        # waypoints: walk the chain from every cell of the component while it stays in sight
        src = cells[None, :].repeat(G, axis=0)  # (G, C) sources c
        los = self._los_table(cells)  # (C, C) local indices
        local = np.full(N_CELLS, -1, dtype=np.int64)
        local[cells] = np.arange(G)
        cur = src.copy()
        way = nxt[np.arange(G)[:, None], src]  # c_1 is always in sight (an adjacent legal cell)
        way = np.where(cells[:, None] == src, src, way)
        cur = way.copy()
        visible = np.ones_like(cur, dtype=bool)
        goal = cells[:, None]
        src_local = local[src]
        for _ in range(4 * N_CELLS):
            active = visible & (cur != goal)
            if not active.any():
                break
            step = nxt[np.arange(G)[:, None], cur]
            seen = los[src_local, local[step]]
            visible = active & seen
            way = np.where(visible, step, way)
            cur = np.where(visible, step, cur)
        rows = cells[:, None] * N_CELLS + cells[None, :]
        self.waypoint[rows.ravel()] = way.astype(np.int16).ravel()
        self.distance[np.ix_(cells, cells)] = dist[:, cells]
        self.next_hop[np.ix_(cells, cells)] = nxt[:, cells].astype(np.int16)
        self.built[k] = True

    def _los_table(self, cells: np.ndarray) -> np.ndarray:
        """LOS between the centres of every pair of the given cells (symmetric, bool (C, C))."""
        C = cells.size
        los = np.eye(C, dtype=bool)
        i, j = np.triu_indices(C, k=1)
        cy, cx = np.divmod(cells, SIDE)
        ax, ay = cx[i] + 0.5, cy[i] + 0.5
        bx, by = cx[j] + 0.5, cy[j] + 0.5
        length = np.hypot(bx - ax, by - ay)
        n_samples = np.ceil(length / LOS_STEP - 1e-9).astype(np.int64) + 1
        ok = np.empty(i.size, dtype=bool)
        order = np.argsort(n_samples, kind="stable")
        edges = np.searchsorted(n_samples[order], np.arange(0, n_samples.max() + 33, 32))
        for lo, hi in zip(edges[:-1], edges[1:]):
            if lo == hi:
                continue
            sel = order[lo:hi]
            K = int(n_samples[sel].max())
            s = np.minimum(np.arange(K)[None, :] * LOS_STEP, length[sel][:, None])  # distances along
            t = s / length[sel][:, None]
            px = ax[sel][:, None] + (bx[sel] - ax[sel])[:, None] * t
            py = ay[sel][:, None] + (by[sel] - ay[sel])[:, None] * t
            qx = np.clip(np.floor(px).astype(np.int64), 0, SIDE - 1)
            qy = np.clip(np.floor(py).astype(np.int64), 0, SIDE - 1)
            ok[sel] = self.trav_flat[qy * SIDE + qx].all(axis=1)
        los[i, j] = ok
        los[j, i] = ok
        return los
