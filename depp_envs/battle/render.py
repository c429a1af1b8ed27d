"""pygame-ce picture of one battle: terrain, units by type and side, HP/shield bars, attack lines."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from depp_envs.battle.world.terrain import MAP_SIZE

if TYPE_CHECKING:
    from depp_envs.battle.env import BattleEnv

CELL = 20  # pixels per distance unit
HUD = 28  # status line height
_SIDE_COLOURS = ((40, 110, 230), (220, 60, 50))  # allies blue, enemies red
_WALL, _FLOOR, _GRID, _CLIFF = (60, 60, 60), (235, 232, 220), (215, 212, 200), (150, 130, 100)
_LETTERS = {
    "marine": "m",
    "marauder": "M",
    "medivac": "+",
    "stalker": "S",
    "zealot": "Z",
    "colossus": "C",
    "zergling": "z",
    "baneling": "b",
    "hydralisk": "H",
    "spine_crawler": "P",
}


def render_battle(env: BattleEnv, env_index: int) -> np.ndarray:
    """An ``H x W x 3`` uint8 picture of battle ``env_index`` (north up)."""
    from depp_envs.core.render import canvas_to_rgb, draw_text, import_pygame, new_canvas

    pygame = import_pygame()
    sim = env.sim
    terrain = env.layout.terrain
    size = MAP_SIZE * CELL
    canvas = new_canvas(size, size + HUD, _WALL)

    def screen(x: float, y: float) -> tuple[int, int]:
        return int(round(x * CELL)), int(round((MAP_SIZE - y) * CELL)) + HUD

    for cy in range(MAP_SIZE):
        for cx in range(MAP_SIZE):
            if terrain.pathing[cy, cx]:
                colour = _FLOOR
            elif terrain.cliff[cy, cx]:
                colour = _CLIFF
            else:
                continue
            left, top = screen(cx, cy + 1)
            pygame.draw.rect(canvas, colour, pygame.Rect(left, top, CELL, CELL))
            pygame.draw.rect(canvas, _GRID, pygame.Rect(left, top, CELL, CELL), 1)
    b = env_index
    x, y, alive = sim.x[b], sim.y[b], sim.alive[b]
    # attack lines: the shots fired during the last agent step
    for u in np.flatnonzero(alive):
        t = int(sim.fired_target[b, u])
        if t >= 0:
            colour = _SIDE_COLOURS[int(sim.is_enemy[u])]
            pygame.draw.line(canvas, colour, screen(x[u], y[u]), screen(x[t], y[t]), 2)
    for u in range(sim.n_units):
        centre = screen(x[u], y[u])
        radius = max(3, int(round(sim.radius[u] * CELL)))
        name = env.layout.type_names[u]
        if not alive[u]:
            pygame.draw.circle(canvas, (160, 160, 160), centre, radius, 1)
            continue
        pygame.draw.circle(canvas, _SIDE_COLOURS[int(sim.is_enemy[u])], centre, radius)
        pygame.draw.circle(canvas, (0, 0, 0), centre, radius, 1)
        draw_text(canvas, _LETTERS.get(name, "?"), centre, size=max(14, radius + 6), color=(255, 255, 255))
        width = 2 * radius + 4
        left = centre[0] - width // 2
        top = centre[1] - radius - 7
        frac = float(sim.hp[b, u] / sim.hp_max[u])
        pygame.draw.rect(canvas, (90, 0, 0), pygame.Rect(left, top, width, 3))
        pygame.draw.rect(canvas, (40, 200, 60), pygame.Rect(left, top, int(round(width * frac)), 3))
        if sim.shield_max[u] > 0:
            sfrac = float(sim.shield[b, u] / sim.shield_max[u])
            pygame.draw.rect(canvas, (60, 200, 255), pygame.Rect(left, top - 4, int(round(width * sfrac)), 3))
    n_a = sim.n_agents
    text = (
        f"{env.map_name}  step {int(env.step_count[b])}/{env.episode_limit}  "
        f"allies {int(alive[:n_a].sum())}/{n_a}  enemies {int(alive[n_a:].sum())}/{sim.n_enemies}"
    )
    pygame.draw.rect(canvas, (250, 250, 250), pygame.Rect(0, 0, size, HUD))
    draw_text(canvas, text, (size // 2, HUD // 2), size=20)
    return canvas_to_rgb(canvas)
