"""pygame-ce frames of Continuous Predator-Prey (docs/reference/continuous_pp.md §12): 700 x 700, camera on the origin.

The visible range is ``max(1, max |coordinate|)`` of the copy's entities, plus a small margin so
that entities on the edge stay whole. Predators are red, prey green, landmarks dark grey, each a
disc of its radius; on request a thin circle shows each predator's view radius. The y axis points
up.
"""

from __future__ import annotations

import numpy as np

from depp_envs.core.render import canvas_to_rgb, import_pygame, new_canvas

FRAME_SIZE = 700
PREDATOR_COLOR = (217, 64, 64)
PREY_COLOR = (64, 179, 77)
LANDMARK_COLOR = (64, 64, 64)
VIEW_COLOR = (240, 190, 190)
BACKGROUND = (255, 255, 255)
#: world units added to the visible range on each side
MARGIN = 0.2


def draw_frame(positions: np.ndarray, n_predators: int, n_prey: int, sizes: np.ndarray, view_radius: float | None = None) -> np.ndarray:
    """Draw one copy: ``positions`` ``[E, 2]`` in entity order, ``sizes`` ``[E]`` radii.

    Returns an ``(700, 700, 3)`` uint8 array. ``view_radius``: draw the predators' view circles.
    """
    pygame = import_pygame()
    positions = np.asarray(positions, dtype=np.float64)
    extent = max(1.0, float(np.max(np.abs(positions))) if positions.size else 1.0) + MARGIN
    half = FRAME_SIZE / 2.0
    scale = half / extent
    canvas = new_canvas(FRAME_SIZE, FRAME_SIZE, BACKGROUND)

    def pixel(point: np.ndarray) -> tuple[int, int]:
        return int(round(half + point[0] * scale)), int(round(half - point[1] * scale))

    def radius(r: float) -> int:
        return max(1, int(round(r * scale)))

    N, M = n_predators, n_prey
    pygame.draw.line(canvas, (235, 235, 235), (0, int(half)), (FRAME_SIZE, int(half)))
    pygame.draw.line(canvas, (235, 235, 235), (int(half), 0), (int(half), FRAME_SIZE))
    for e in range(N + M, len(positions)):
        pygame.draw.circle(canvas, LANDMARK_COLOR, pixel(positions[e]), radius(sizes[e]))
    if view_radius is not None and np.isfinite(view_radius) and view_radius > 0:
        for e in range(N):
            pygame.draw.circle(canvas, VIEW_COLOR, pixel(positions[e]), radius(view_radius), 1)
    for e in range(N, N + M):
        pygame.draw.circle(canvas, PREY_COLOR, pixel(positions[e]), radius(sizes[e]))
    for e in range(N):
        pygame.draw.circle(canvas, PREDATOR_COLOR, pixel(positions[e]), radius(sizes[e]))
    return canvas_to_rgb(canvas)
