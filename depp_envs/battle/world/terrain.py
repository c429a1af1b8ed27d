"""Terrain: the 32 x 32 walkability grid, cliff levels and goal steering (docs/reference/battle.md §2.3, §4.2-§4.4).

A :class:`Terrain` is built from a layout name (``"band"``, ``"open"``) or from a grid in the
spec's legend (``#`` blocked, ``~`` cliff, ``0``-``2`` walkable with that level, ``A``-``D`` named
walkable points). Cells are indexed ``32 * cy + cx``. All lookups are vectorised; positions outside
the map read as blocked (for masks and movement) or as 1 (for the pathing/height features).

Layouts whose traversable set is a rectangle (band, open) skip the path tables: there every
waypoint is the goal itself (§4.3). Grids with walls (the named layouts of
:mod:`depp_envs.battle.data.layouts` or a custom grid) use the global path planning tables of §4.3
(:mod:`depp_envs.battle.world.pathing`), looked up by fancy indexing in :meth:`Terrain.resolve_goals`.
"""

from __future__ import annotations

import numpy as np

from depp_envs.battle.data.layouts import GRIDS
from depp_envs.battle.data.units import AIR, CLIFF_WALKER, GROUND, STRUCTURE
from depp_envs.battle.world.pathing import N_CELLS, path_tables

MAP_SIZE = 32
_EPS_EDGE = 1e-6


def _grid_from_rows(rows: list[str]) -> np.ndarray:
    if len(rows) != MAP_SIZE or any(len(r) != MAP_SIZE for r in rows):
        raise ValueError(f"a terrain grid needs {MAP_SIZE} rows of {MAP_SIZE} characters (row y = 31 first)")
    return np.array([list(r) for r in rows[::-1]])  # [cy, cx]


def layout_rows(name: str) -> list[str]:
    """The 32 grid rows (y = 31 first) of a named layout."""
    if name == "open":
        return ["1" * MAP_SIZE] * MAP_SIZE
    if name == "band":
        return ["1" * MAP_SIZE if 8 <= y <= 23 else "#" * MAP_SIZE for y in range(MAP_SIZE - 1, -1, -1)]
    if name in GRIDS:
        return list(GRIDS[name])
    raise ValueError(f"unknown terrain layout {name!r}; known: band, open, {', '.join(GRIDS)} (or pass a 32-row grid)")


class Terrain:
    """Walkability, cliff levels and traversability per mobility class of one map.

    Args:
        layout: ``"band"``, ``"open"`` or a list of 32 strings of 32 cells (row y = 31 first).
        path_planning: False makes every unit steer straight at its goal (diagnostics only).
    """

    def __init__(self, layout: str | list[str], path_planning: bool = True) -> None:
        self.name = layout if isinstance(layout, str) else "custom"
        chars = _grid_from_rows(layout_rows(layout) if isinstance(layout, str) else list(layout))
        unknown = set(np.unique(chars)) - set("#~012ABCD")
        if unknown:
            raise ValueError(f"terrain grid has unknown cell characters {sorted(unknown)}; allowed: # ~ 0 1 2 A B C D")
        self.chars = chars
        self.path_planning = bool(path_planning)
        digit = np.isin(chars, list("012"))
        letter = np.isin(chars, list("ABCD"))
        #: SMAC pathing grid [cy, cx]: 1 on digit and letter cells
        self.pathing = digit | letter
        self.cliff = chars == "~"
        level = np.full(chars.shape, -1, dtype=np.int64)
        level[digit] = chars[digit].astype(np.int64)
        for cy, cx in zip(*np.nonzero(letter)):  # a letter takes the level of the cell to its left
            level[cy, cx] = level[cy, cx - 1] if cx > 0 and level[cy, cx - 1] >= 0 else 1
        self.level = level
        #: height feature (obs_terrain_height): 0.25 * (level + 1) on walkable cells, 0 elsewhere
        self.height = np.where(self.pathing, 0.25 * (level + 1), 0.0)
        # traversable cells per mobility class, padded by one blocked cell on each side: [(cy+1)*34 + cx+1]
        trav = {
            GROUND: self.pathing,
            CLIFF_WALKER: self.pathing | self.cliff,
            AIR: np.ones_like(self.pathing),
            STRUCTURE: self.pathing,
        }
        self._padded = {}
        for m, grid in trav.items():
            padded = np.zeros((MAP_SIZE + 2, MAP_SIZE + 2), dtype=bool)
            padded[1:-1, 1:-1] = grid
            if m == AIR:
                padded[1:-1, 1:-1] = True
            self._padded[m] = padded.ravel()
        self._pathing_pad = np.zeros((MAP_SIZE + 2, MAP_SIZE + 2), dtype=bool)
        self._pathing_pad[1:-1, 1:-1] = self.pathing
        self._pathing_pad = self._pathing_pad.ravel()
        self.rects = {m: self._rectangle(trav[m]) for m in (GROUND, CLIFF_WALKER, AIR)}
        self.rects[STRUCTURE] = self.rects[GROUND]
        self._trav = trav
        self._tables: dict = {}

    def tables(self, mobility: int):
        """The §4.3 path tables (:class:`~depp_envs.battle.world.pathing.PathTables`) of a mobility class."""
        m = GROUND if mobility == STRUCTURE else int(mobility)
        if m not in self._tables:
            self._tables[m] = path_tables(self._trav[m])
        return self._tables[m]

    @staticmethod
    def _rectangle(grid: np.ndarray) -> tuple[int, int, int, int] | None:
        """(cx0, cx1, cy0, cy1) if the traversable set is one full rectangle, else None."""
        ys, xs = np.nonzero(grid)
        if ys.size == 0:
            return None
        cx0, cx1, cy0, cy1 = int(xs.min()), int(xs.max()), int(ys.min()), int(ys.max())
        if grid[cy0 : cy1 + 1, cx0 : cx1 + 1].all() and grid.sum() == (cx1 - cx0 + 1) * (cy1 - cy0 + 1):
            return cx0, cx1, cy0, cy1
        return None

    # ------------------------------------------------------------------ vectorised lookups
    @staticmethod
    def _padded_index(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        cx = np.clip(np.floor(x), -1, MAP_SIZE).astype(np.int64)
        cy = np.clip(np.floor(y), -1, MAP_SIZE).astype(np.int64)
        return (cy + 1) * (MAP_SIZE + 2) + (cx + 1)

    def traversable(self, mobility: np.ndarray | int, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Whether each point's cell is traversable for its mobility class (outside the map: no)."""
        if np.ndim(mobility) == 0:
            rect = self.rects[int(mobility)]
            if rect is not None:  # a rectangle of cells: four comparisons
                cx0, cx1, cy0, cy1 = rect
                return (x >= cx0) & (x < cx1 + 1) & (y >= cy0) & (y < cy1 + 1)
            return self._padded[int(mobility)][self._padded_index(x, y)]
        idx = self._padded_index(x, y)
        out = self._padded[GROUND][idx]
        for m in (CLIFF_WALKER, AIR):
            sel = mobility == m
            if np.any(sel):
                out = np.where(sel, self._padded[m][idx], out)
        return out

    def walkable_cells(self, cx: np.ndarray, cy: np.ndarray) -> np.ndarray:
        """SMAC pathing grid at integer cells (outside the map: False), for the move mask."""
        cxc = np.clip(cx, -1, MAP_SIZE)
        cyc = np.clip(cy, -1, MAP_SIZE)
        return self._pathing_pad[(cyc + 1) * (MAP_SIZE + 2) + (cxc + 1)]

    def pathing_feature(self, cx: np.ndarray, cy: np.ndarray) -> np.ndarray:
        """obs_pathing_grid values at integer cells: the pathing grid, 1 outside the map."""
        inside = (cx >= 0) & (cx < MAP_SIZE) & (cy >= 0) & (cy < MAP_SIZE)
        vals = self.pathing[np.clip(cy, 0, MAP_SIZE - 1), np.clip(cx, 0, MAP_SIZE - 1)]
        return np.where(inside, vals, True).astype(np.float32)

    def height_feature(self, cx: np.ndarray, cy: np.ndarray) -> np.ndarray:
        """obs_terrain_height values at integer cells: 0.25 (level + 1), 0 on blocked cells, 1 outside."""
        inside = (cx >= 0) & (cx < MAP_SIZE) & (cy >= 0) & (cy < MAP_SIZE)
        vals = self.height[np.clip(cy, 0, MAP_SIZE - 1), np.clip(cx, 0, MAP_SIZE - 1)]
        return np.where(inside, vals, 1.0).astype(np.float32)

    def resolve_goals(
        self, mobility: int, px: np.ndarray, py: np.ndarray, qx: np.ndarray, qy: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Steps 1-3 of docs/reference/battle.md §4.4 for units of one mobility class.

        Returns ``(qx', qy', aim_x, aim_y)``: the goal after clamping and replacement by the nearest
        traversable cell centre of the unit's component, and the point to steer at this tick.
        """
        if mobility == AIR:
            qx = np.minimum(np.maximum(qx, 0.0), MAP_SIZE - _EPS_EDGE)
            qy = np.minimum(np.maximum(qy, 0.0), MAP_SIZE - _EPS_EDGE)
            return qx, qy, qx, qy
        rect = self.rects[mobility]
        if rect is None:
            return self._resolve_planned(mobility, px, py, qx, qy)
        cx0, cx1, cy0, cy1 = rect
        # step 2: a goal whose cell lies outside the rectangle of cells is replaced by the centre of
        # the nearest traversable cell; goals inside are kept as they are
        outside = (qx < cx0) | (qx >= cx1 + 1) | (qy < cy0) | (qy >= cy1 + 1)
        idx = np.flatnonzero(outside)
        if idx.size:  # step 1 (clamp into the map) can only matter here; fix the few outside goals
            ox = np.minimum(np.maximum(qx.ravel()[idx], 0.0), MAP_SIZE - _EPS_EDGE)
            oy = np.minimum(np.maximum(qy.ravel()[idx], 0.0), MAP_SIZE - _EPS_EDGE)
            still = (ox < cx0) | (ox >= cx1 + 1) | (oy < cy0) | (oy >= cy1 + 1)
            ox = np.where(still, np.minimum(np.maximum(np.floor(ox), cx0), cx1) + 0.5, ox)
            oy = np.where(still, np.minimum(np.maximum(np.floor(oy), cy0), cy1) + 0.5, oy)
            qx = qx.copy()
            qy = qy.copy()
            qx.ravel()[idx] = ox
            qy.ravel()[idx] = oy
        return qx, qy, qx, qy

    def _resolve_planned(
        self, mobility: int, px: np.ndarray, py: np.ndarray, qx: np.ndarray, qy: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """§4.4 steps 1-3 on a grid with walls: nearest-cell goal replacement and table waypoints."""
        tab = self.tables(mobility)
        qx = np.minimum(np.maximum(qx, 0.0), MAP_SIZE - _EPS_EDGE)
        qy = np.minimum(np.maximum(qy, 0.0), MAP_SIZE - _EPS_EDGE)
        cq = np.floor(qy).astype(np.int64) * MAP_SIZE + np.floor(qx).astype(np.int64)
        cpx = np.clip(np.floor(px), 0, MAP_SIZE - 1).astype(np.int64)
        cpy = np.clip(np.floor(py), 0, MAP_SIZE - 1).astype(np.int64)
        cp = cpy * MAP_SIZE + cpx
        comp_p = tab.comp[cp]
        on_grid = comp_p >= 0  # units off this class's grid (other classes in the same arrays) aim at q
        kp = tab.comp_safe[cp]
        replace = on_grid & (tab.comp[cq] != comp_p)
        if replace.any():
            near = tab.near_flat[kp * N_CELLS + cq]
            qx = np.where(replace, near % MAP_SIZE + 0.5, qx)
            qy = np.where(replace, near // MAP_SIZE + 0.5, qy)
            cq = np.where(replace, near, cq)
        if not self.path_planning:
            return qx, qy, qx, qy
        if not tab.built[kp[on_grid]].all():
            tab.ensure(kp[on_grid])
        w = tab.waypoint[cq * N_CELLS + cp].astype(np.int64)
        direct = (cq == cp) | (w == cq) | (w < 0) | ~on_grid
        if direct.all():
            return qx, qy, qx, qy
        ax = np.where(direct, qx, w % MAP_SIZE + 0.5)
        ay = np.where(direct, qy, w // MAP_SIZE + 0.5)
        return qx, qy, ax, ay
