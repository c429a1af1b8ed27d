"""The user-defined map format, ``depp/Battle-custom-v0`` (issue 6; docs/battle.md)."""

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
        ({"enemies": [{"point": [23, 16], "units": {"zergling": -1}}]}, "positive int"),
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
