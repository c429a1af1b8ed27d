"""Discrete PP rendering with pygame-ce, headless (docs/reference/discrete_pp.md §12)."""

from __future__ import annotations

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

import gymnasium as gym
import numpy as np
import pytest
from dpp_scenes import CATCH, STAY, scene
from pettingzoo.test import render_test

from depp_envs import discrete_pp_v0
from depp_envs.predator_prey import render as dpp_render

pytestmark = [pytest.mark.filterwarnings("ignore:The old environment creation API:DeprecationWarning"), pytest.mark.render]


def cell_pixel(frame: np.ndarray, row: int, col: int) -> tuple[int, int, int]:
    """The colour near the centre of a cell (off the index text and off the frozen cross)."""
    c = dpp_render.CELL
    return tuple(int(v) for v in frame[row * c + c // 2 - 9, col * c + c // 2 - 3])


def test_pettingzoo_render_test():
    render_test(lambda render_mode=None: discrete_pp_v0.env(render_mode=render_mode))


def test_rgb_array_frame_shows_the_world():
    env, _ = scene(predators=[[5, 4], [5, 6], [0, 0]], stags=[[5, 5], [9, 9]], hares=[[2, 7]])
    frame = env.render_rgb(0)
    assert frame.shape == (320, 320, 3) and frame.dtype == np.uint8
    assert cell_pixel(frame, 0, 0) == dpp_render.PREDATOR
    assert cell_pixel(frame, 5, 5) == dpp_render.STAG
    assert cell_pixel(frame, 2, 7) == dpp_render.HARE
    assert cell_pixel(frame, 7, 2) == dpp_render.BACKGROUND
    assert tuple(frame[32, 100]) == dpp_render.GRID_LINE  # a horizontal grid line
    env.step(np.array([[CATCH, CATCH, STAY]]))
    frame = env.render_rgb(0)
    assert cell_pixel(frame, 5, 4) == dpp_render.FROZEN_FILL  # frozen predators are marked differently
    assert cell_pixel(frame, 5, 5) == dpp_render.BACKGROUND  # the caught stag is gone


def test_general_world_shape():
    env, _ = scene(predators=[[0, 0]], stags=[[2, 6]], world_shape=[3, 7])
    assert env.render_rgb().shape == (96, 224, 3)


def test_observation_windows_on_request():
    env, _ = scene(predators=[[5, 5]], stags=[[0, 0]])
    plain = env.render_rgb(0)
    env.render_obs_windows = True
    windows = env.render_rgb(0)
    assert cell_pixel(plain, 3, 3) == dpp_render.BACKGROUND
    assert cell_pixel(windows, 3, 3) != dpp_render.BACKGROUND  # (3, 3) lies inside the 5 x 5 window
    assert cell_pixel(windows, 2, 2) == dpp_render.BACKGROUND  # (2, 2) does not
    env2, _ = scene(predators=[[5, 5]], stags=[[0, 0]], render_obs_windows=True)
    np.testing.assert_array_equal(env2.render_rgb(0), windows)


def test_render_modes_through_the_adapters():
    env = discrete_pp_v0.parallel_env(render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (320, 320, 3) and frame.dtype == np.uint8
    env.close()
    env.close()  # idempotent
    human = discrete_pp_v0.parallel_env(render_mode="human")
    human.reset(seed=0)
    assert human.render() is None
    human.close()
    none = discrete_pp_v0.parallel_env()
    none.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode=None"):
        assert none.render() is None
    genv = gym.make("depp_envs:depp/DiscretePP-v0", render_mode="rgb_array")
    genv.reset(seed=0)
    assert genv.render().shape == (320, 320, 3)
    genv.close()


def test_batched_render_any_copy():
    env, _ = scene(predators=[[5, 5]], stags=[[0, 0]], num_envs=3)
    assert env.render_rgb(2).shape == (320, 320, 3)
    with pytest.raises(ValueError, match="env_index"):
        env.render_rgb(3)
