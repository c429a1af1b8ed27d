"""The user-defined map format, ``depp/Battle-custom-v0`` (docs/battle.md)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import depp_envs
from depp_envs.battle import BattleEnv

MAP = {
    "allies": [{"point": [9, 16], "units": {"marine": 2, "marauder": 1}}],
    "enemies": [{"point": [23, 16], "units": {"zergling": 4}}],
    "limit": 50,
    "terrain": "band",
}


def test_custom_map_sizes_by_hand():
    # nA 3, nE 4, nAct 6 + 4 = 10; type bits: marine, marauder, zergling -> tb 3; races T v Z (no shields)
    # obs = 4 + 4 * (4 + 3 + 1) + 2 * (4 + 3 + 1) + (1 + 3) = 56
    # state = 3 * (4 + 3) + 4 * (3 + 3) + 3 * 10 = 75; max_reward = 4 * 10 + 200 + 4 * 35 = 380
    env = depp_envs.make_batched("depp/Battle-custom-v0", num_envs=2, seed=0, map=MAP)
    assert (env.n_agents, env.n_actions, env.obs_dim, env.state_dim, env.episode_limit) == (3, 10, 56, 75, 50)
    assert env.max_reward == 380
    step = env.reset()
    assert step.obs.shape == (2, 3, 56) and step.state.shape == (2, 75)
    assert env.layout.type_names == ["marine", "marine", "marauder"] + ["zergling"] * 4
    # the enemy attack-moves to the first ally group's point by default
    assert (env.sim.goal_x[0, 3], env.sim.goal_y[0, 3]) == (9.0, 16.0)
    step = env.step(np.ones((2, 3), dtype=np.int64))
    assert step.obs.shape == (2, 3, 56)


def test_custom_map_from_a_json_file_and_pettingzoo(tmp_path):
    path = tmp_path / "duel.json"
    grid = ["#" * 32] * 8 + ["1" * 32] * 16 + ["#" * 32] * 8
    path.write_text(json.dumps({**MAP, "terrain": grid, "enemy_order": {"kind": "none"}, "name": "duel"}))
    env = depp_envs.make("depp/Battle-custom-v0", map=str(path))
    obs, _ = env.reset(seed=0)
    assert list(obs) == ["marine_0", "marine_1", "marauder_0"]
    env.close()


@pytest.mark.parametrize(
    "change, message",
    [
        ({"limit": 0}, "'limit' must be a positive int"),
        ({"allies": []}, "'allies' must be a non-empty list"),
        ({"allies": [{"point": [9, 16], "units": {"tank": 1}}]}, "unknown unit type 'tank'"),
        ({"allies": [{"point": [40, 16], "units": {"marine": 1}}]}, "outside the map"),
        ({"enemies": [{"point": [23, 16], "units": {"zergling": -1}}]}, r"count of 'zergling' must be an int in \[1, 128\], got -1"),
        ({"enemies": [{"point": [23, 16], "units": {"zergling": 10**8}}]}, r"must be an int in \[1, 128\], got 100000000"),
        (
            {"enemies": [{"point": [23, 16], "units": {"zergling": 100}}, {"point": [23, 8], "units": {"zergling": 29}}]},
            "'enemies' has 129 units; a side may have at most 128",
        ),
        ({"allies": [{"point": [9, 16], "units": {"spine_crawler": 1}}]}, "'spine_crawler' is a static structure and can only be an enemy"),
        ({"allies": [{"units": {"marine": 1}}]}, "must be a dict with exactly the keys 'point' and 'units'"),
        ({"terrain": 5}, "'terrain' must be a layout name or a grid of 32 strings, got 5"),
        ({"name": 5}, "'name' must be a non-empty string, got 5"),
        ({"enemy_order": {"kind": "random_point", "point": [9, 16], "span": [float("nan"), 0]}}, "two finite numbers >= 0"),
        ({"enemy_order": {"kind": "random_point", "point": [9, 16], "span": [-1, 0]}}, "two finite numbers >= 0"),
        ({"allies": [{"point": [float("nan"), 16], "units": {"marine": 1}}]}, "outside the map"),
        ({"terrain": ["1" * 31] * 32}, "bad 'terrain'"),
        ({"enemy_order": {"kind": "charge"}}, "'enemy_order' must be a dict"),
        ({"enemy_order": {"kind": "attack_colossi"}}, "needs at least one ally Colossus"),
        ({"colour": "red"}, "unknown keys"),
        ({"map_type": "marines"}, "does not cover the unit types"),
    ],
)
def test_custom_map_is_validated_with_clear_errors(change, message):
    with pytest.raises(ValueError, match=message):
        BattleEnv(map={**MAP, **change})


def test_custom_id_without_a_map_is_refused():
    with pytest.raises(ValueError, match="needs map="):
        depp_envs.make_batched("depp/Battle-custom-v0", num_envs=1)
