"""pygame-ce picture of one Discrete Predator-Prey copy (docs/reference/discrete_pp.md §12).

Cells are ``CELL`` = 32 pixels. Grid lines are light grey; active predators are red squares with
their index, frozen predators a grey square crossed in dark red at the cell where they froze
(drawn underneath, since with ``remove_frozen=True`` the cell may be occupied again), stags brown
discs and hares blue discs. With ``show_windows`` every active predator's observation window is
tinted and outlined.
"""

from __future__ import annotations

import numpy as np

from depp_envs.core.render import canvas_to_rgb, draw_text, import_pygame, new_canvas
from depp_envs.predator_prey.config import DiscretePPConfig

CELL = 32
BACKGROUND = (255, 255, 255)
GRID_LINE = (200, 200, 200)
PREDATOR = (220, 30, 30)
FROZEN_FILL = (170, 170, 170)
FROZEN_CROSS = (110, 0, 0)
STAG = (139, 90, 43)
HARE = (40, 90, 220)
WINDOW_FILL = (255, 200, 0, 45)
WINDOW_EDGE = (230, 150, 0)


def draw_world(
    cfg: DiscretePPConfig,
    *,
    predators: np.ndarray,
    frozen: np.ndarray,
    prey: np.ndarray,
    prey_types: np.ndarray,
    prey_alive: np.ndarray,
    show_windows: bool = False,
) -> np.ndarray:
    """Draw one copy; returns an ``(H * CELL, W * CELL, 3)`` uint8 array."""
    pygame = import_pygame()
    H, W = cfg.world_shape
    canvas = new_canvas(W * CELL, H * CELL, BACKGROUND)
    for c in range(W + 1):
        pygame.draw.line(canvas, GRID_LINE, (c * CELL, 0), (c * CELL, H * CELL))
    for r in range(H + 1):
        pygame.draw.line(canvas, GRID_LINE, (0, r * CELL), (W * CELL, r * CELL))

    if show_windows:
        ry, rx = cfg.agent_obs
        overlay = pygame.Surface((W * CELL, H * CELL), pygame.SRCALPHA)
        for i, (r, c) in enumerate(predators.tolist()):
            if frozen[i]:
                continue
            top, left = max(r - ry, 0), max(c - rx, 0)
            bottom, right = min(r + ry, H - 1), min(c + rx, W - 1)
            rect = pygame.Rect(left * CELL, top * CELL, (right - left + 1) * CELL, (bottom - top + 1) * CELL)
            overlay.fill(WINDOW_FILL, rect)
            pygame.draw.rect(canvas, WINDOW_EDGE, rect, 1)
        canvas.blit(overlay, (0, 0))

    pad = 4
    for i, (r, c) in enumerate(predators.tolist()):
        if not frozen[i]:
            continue
        rect = pygame.Rect(c * CELL + pad, r * CELL + pad, CELL - 2 * pad, CELL - 2 * pad)
        pygame.draw.rect(canvas, FROZEN_FILL, rect)
        pygame.draw.line(canvas, FROZEN_CROSS, rect.topleft, rect.bottomright, 3)
        pygame.draw.line(canvas, FROZEN_CROSS, rect.topright, rect.bottomleft, 3)

    for j, (r, c) in enumerate(prey.tolist()):
        if not prey_alive[j]:
            continue
        color = STAG if int(prey_types[j]) == 0 else HARE
        pygame.draw.circle(canvas, color, (c * CELL + CELL // 2, r * CELL + CELL // 2), CELL // 2 - pad)

    for i, (r, c) in enumerate(predators.tolist()):
        if frozen[i]:
            continue
        rect = pygame.Rect(c * CELL + pad, r * CELL + pad, CELL - 2 * pad, CELL - 2 * pad)
        pygame.draw.rect(canvas, PREDATOR, rect)
        draw_text(canvas, str(i), rect.center, size=18, color=(255, 255, 255))
    return canvas_to_rgb(canvas)
