"""Rendering of Continuous Predator-Prey (docs/reference/continuous_pp.md §12): 700 x 700 uint8 frames, headless."""

from __future__ import annotations

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from depp_envs import continuous_pp_v0  # noqa: E402
from depp_envs.continuous_pp import ContinuousPredatorPrey  # noqa: E402
from depp_envs.continuous_pp.render import LANDMARK_COLOR, PREDATOR_COLOR, PREY_COLOR, VIEW_COLOR  # noqa: E402

pytestmark = pytest.mark.render

LAYOUT = {
    "predators": [[0.5, 0.5], [-0.5, 0.5], [0.0, -0.8]],
    "prey": [[-0.5, -0.5]],
    "landmarks": [[0.5, -0.5], [1.0, 0.0]],
}


def _pixel(x: float, y: float, extent: float) -> tuple[int, int]:
    """(row, column) of world point (x, y): origin at the centre, y up, 350 px per extent + 0.2 margin."""
    scale = 350.0 / (extent + 0.2)
    return int(round(350 - y * scale)), int(round(350 + x * scale))


def test_rgb_frame_shows_entities_in_their_colours():
    env = ContinuousPredatorPrey(render_mode="rgb_array")
    env.reset(seed=0, options={"layout": LAYOUT})
    frame = env.render_rgb(0)
    assert frame.shape == (700, 700, 3) and frame.dtype == np.uint8
    extent = 1.0  # max(1, max |coordinate|) with every coordinate within [-1, 1]
    for x, y in LAYOUT["predators"]:
        assert tuple(frame[_pixel(x, y, extent)]) == PREDATOR_COLOR
    assert tuple(frame[_pixel(-0.5, -0.5, extent)]) == PREY_COLOR
    for x, y in LAYOUT["landmarks"]:
        assert tuple(frame[_pixel(x, y, extent)]) == LANDMARK_COLOR
    assert tuple(frame[5, 5]) == (255, 255, 255)


def test_camera_range_grows_with_the_farthest_entity():
    env = ContinuousPredatorPrey()
    layout = {**LAYOUT, "landmarks": [[0.5, -0.5], [3.0, 0.0]]}
    env.reset(seed=0, options={"layout": layout})
    frame = env.render_rgb(0)
    assert tuple(frame[_pixel(3.0, 0.0, 3.0)]) == LANDMARK_COLOR
    assert tuple(frame[_pixel(0.5, 0.5, 3.0)]) == PREDATOR_COLOR


def test_view_radius_on_request():
    plain = ContinuousPredatorPrey()
    circles = ContinuousPredatorPrey(render_view_radius=True)
    for env in (plain, circles):
        env.reset(seed=0, options={"layout": LAYOUT})
    assert not np.any(np.all(plain.render_rgb(0) == VIEW_COLOR, axis=-1))
    assert np.any(np.all(circles.render_rgb(0) == VIEW_COLOR, axis=-1))


def test_render_copy_index_is_checked():
    env = ContinuousPredatorPrey(num_envs=2)
    env.reset(seed=0)
    assert env.render_rgb(1).shape == (700, 700, 3)
    with pytest.raises(ValueError, match="env_index"):
        env.render_rgb(2)


def test_parallel_env_rgb_and_human_modes_headless():
    env = continuous_pp_v0.parallel_env(render_mode="rgb_array")
    env.reset(seed=0)
    assert env.render().shape == (700, 700, 3)
    env.close()
    human = continuous_pp_v0.parallel_env(render_mode="human")
    human.reset(seed=0)
    human.step({a: human.action_space(a).sample() for a in human.agents})  # draws the frame
    assert human.render() is None
    human.close()
    human.close()  # idempotent
