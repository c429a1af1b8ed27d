"""pygame-ce drawing helpers shared by every task's renderer.

pygame is imported lazily, only when something is drawn, so the environments import and run
without the ``render`` extra. Install it with ``pip install "depp-marl[render]"`` (pygame-ce).
"""

from __future__ import annotations

import os
import warnings
from typing import Any

import numpy as np


def import_pygame() -> Any:
    """Import pygame (provided by pygame-ce) or explain how to install it."""
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    try:
        import pygame
    except ImportError as error:  # pragma: no cover - depends on the install
        raise ImportError('rendering needs pygame-ce: pip install "depp-marl[render]"') from error
    return pygame


def new_canvas(width: int, height: int, background: tuple[int, int, int] = (255, 255, 255)) -> Any:
    """An off-screen pygame Surface filled with ``background``."""
    pygame = import_pygame()
    surface = pygame.Surface((int(width), int(height)))
    surface.fill(background)
    return surface


def canvas_to_rgb(surface: Any) -> np.ndarray:
    """The Surface as an ``H x W x 3`` uint8 array (pygame stores W x H)."""
    pygame = import_pygame()
    return np.ascontiguousarray(np.transpose(pygame.surfarray.array3d(surface), (1, 0, 2)), dtype=np.uint8)


def draw_text(surface: Any, text: str, center: tuple[float, float], size: int = 18, color: tuple[int, int, int] = (0, 0, 0)) -> None:
    """Draw ``text`` centred at ``center`` with pygame's default font."""
    pygame = import_pygame()
    if not pygame.font.get_init():
        pygame.font.init()
    font = pygame.font.Font(None, size)
    image = font.render(text, True, color)
    surface.blit(image, image.get_rect(center=(int(center[0]), int(center[1]))))


#: SDL video drivers that draw into memory, not on a screen
HEADLESS_DRIVERS = ("offscreen", "dummy")


def check_display() -> None:
    """Raise ``RuntimeError`` unless pygame can open a window on a screen.

    Without a display SDL falls back to a driver that draws into memory, so a "human" window would
    show nothing; that is refused, unless ``SDL_VIDEODRIVER`` names such a driver on purpose.
    """
    pygame = import_pygame()
    try:
        pygame.display.init()
        driver = pygame.display.get_driver()
    except pygame.error as error:
        raise RuntimeError(f"render_mode='human' needs a display, and pygame could not open one ({error})") from None
    if driver in HEADLESS_DRIVERS and os.environ.get("SDL_VIDEODRIVER") != driver:
        pygame.display.quit()
        raise RuntimeError(
            f"render_mode='human' needs a display, and there is none (pygame's video driver is {driver!r}); "
            "use render_mode='rgb_array', or record the episode to a file"
        )


class CopyRenderer:
    """Pictures of copy 0 of a core for the single-copy adapters: frames, or a window for "human"."""

    def __init__(self, core: Any, title: str, fps: int) -> None:
        self.core = core
        self.title = title
        self.fps = int(fps)
        self._window: HumanWindow | None = None

    def render(self, mode: str | None) -> np.ndarray | None:
        """The frame for ``"rgb_array"``; shows it and returns None for ``"human"``; warns for None."""
        if mode is None:
            warnings.warn(f"{self.core.env_name}: render() called with render_mode=None; nothing drawn", stacklevel=3)
            return None
        frame = self.core.render_rgb(0)
        if mode == "rgb_array":
            return frame
        if self._window is None:
            self._window = HumanWindow(self.title, self.fps)
        self._window.show(frame)
        return None

    def close(self) -> None:
        """Close the window (if any) and the core."""
        if self._window is not None:
            self._window.close()
            self._window = None
        self.core.close()


class HumanWindow:
    """A lazily created pygame window showing ``H x W x 3`` frames at ``fps``."""

    def __init__(self, title: str, fps: int) -> None:
        self.title = title
        self.fps = int(fps)
        self._screen = None
        self._clock = None

    def show(self, frame: np.ndarray) -> None:
        pygame = import_pygame()
        height, width = frame.shape[:2]
        if self._screen is None:
            check_display()
            pygame.display.set_caption(self.title)
            self._screen = pygame.display.set_mode((width, height))
            self._clock = pygame.time.Clock()
        pygame.surfarray.blit_array(self._screen, np.transpose(frame, (1, 0, 2)))
        pygame.event.pump()
        pygame.display.flip()
        self._clock.tick(self.fps)

    def close(self) -> None:
        if self._screen is not None:
            pygame = import_pygame()
            pygame.display.quit()
            self._screen = None
