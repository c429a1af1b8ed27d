"""Discrete PP configuration: spec defaults, presets, sizes and refusal of bad input (docs/reference/discrete_pp.md §3, §7-8, §10-11)."""

from __future__ import annotations

import numpy as np
import pytest
from dpp_scenes import make
from gymnasium import spaces

from depp_envs.predator_prey import DEFAULTS, PRESETS, REFERENCE_ONLY, DiscretePredatorPrey

# docs/reference/discrete_pp.md §10, typed in from the spec table (not read from the code)
SPEC_DEFAULTS = {
    "world_shape": [10, 10],
    "n_agents": 8,
    "n_stags": 8,
    "n_hare": 0,
    "agent_obs": [2, 2],
    "capture_action": True,
    "capture_action_conditions": [2, 1],
    "capture_conditions": [0, 1],
    "capture_freezes": True,
    "capture_terminal": False,
    "remove_frozen": True,
    "miscapture_punishment": 0,
    "reward_stag": 10,
    "reward_hare": 1,
    "reward_collision": 0,
    "reward_time": 0,
    "episode_limit": 200,
    "p_stags_rest": 0.0,
    "p_hare_rest": 0.0,
    "prevent_cannibalism": True,
}

# docs/reference/discrete_pp.md §11
SPEC_PRESETS = {
    "pymarl2": 0.0,
    "dcg_punish_1": -1.0,
    "dcg_punish_1_25": -1.25,
    "dcg_punish_1_5": -1.5,
    "pred_prey_punish": -2.0,
    "dcg_punish_2": -2.0,
}

# docs/reference/discrete_pp.md §10, the reference keys accepted only at their default value
SPEC_REFERENCE_ONLY = {
    "agent_move_block": [0, 1, 2],
    "toroidal": False,
    "observe_state": False,
    "observe_walls": False,
    "observe_ids": False,
    "observe_one_hot": False,
    "directed_observations": False,
    "directed_cone_narrow": True,
    "directed_exta_actions": True,
    "mountain_slope": 0.0,
    "mountain_spawn": False,
    "mountain_agent_row": -1,
    "random_ghosts": False,
    "random_ghosts_prob": 0.5,
    "random_ghosts_mul": -1,
    "random_ghosts_indicator": False,
    "state_as_graph": False,
    "truncate_episodes": True,
    "intersection_global_view": False,
    "intersection_unknown": False,
    "print_caught_prey": False,
    "print_frozen_agents": False,
    "map_name": "stag_hunt",
}

# a value other than the default for each reference-only key
NON_DEFAULT = {
    "agent_move_block": [0],
    "toroidal": True,
    "observe_state": True,
    "observe_walls": True,
    "observe_ids": True,
    "observe_one_hot": True,
    "directed_observations": True,
    "directed_cone_narrow": False,
    "directed_exta_actions": False,
    "mountain_slope": 0.1,
    "mountain_spawn": True,
    "mountain_agent_row": 3,
    "random_ghosts": True,
    "random_ghosts_prob": 0.25,
    "random_ghosts_mul": 1,
    "random_ghosts_indicator": True,
    "state_as_graph": True,
    "truncate_episodes": False,
    "intersection_global_view": True,
    "intersection_unknown": True,
    "print_caught_prey": True,
    "print_frozen_agents": True,
    "map_name": "ghost_hunt",
}


def test_defaults_match_the_spec_table_exactly():
    assert set(DEFAULTS) == set(SPEC_DEFAULTS)
    cfg = DiscretePredatorPrey().config.as_dict()
    for key, value in SPEC_DEFAULTS.items():
        got = cfg[key]
        assert (list(got) if isinstance(got, tuple) else got) == value, key
        assert type(got) is not bool or type(value) is bool, key


def test_presets_match_the_spec_table_and_differ_only_in_punishment():
    assert {name: fixed["miscapture_punishment"] for name, fixed in PRESETS.items()} == SPEC_PRESETS
    base = DiscretePredatorPrey().config.as_dict()
    for name, punishment in SPEC_PRESETS.items():
        cfg = DiscretePredatorPrey(preset=name).config.as_dict()
        assert cfg["miscapture_punishment"] == punishment
        assert {k: v for k, v in cfg.items() if k != "miscapture_punishment"} == {
            k: v for k, v in base.items() if k != "miscapture_punishment"
        }


def test_explicit_punishment_wins_over_the_preset():
    assert DiscretePredatorPrey(preset="pred_prey_punish", miscapture_punishment=-3).config.miscapture_punishment == -3.0


def test_unknown_preset_and_unknown_key_raise():
    with pytest.raises(ValueError, match="unknown preset 'nope'"):
        DiscretePredatorPrey(preset="nope")
    with pytest.raises(ValueError, match="unknown configuration key"):
        DiscretePredatorPrey(n_predators=3)


def test_spaces_sizes_and_caching():
    env = make()
    assert env.observation_space == spaces.Box(0.0, 1.0, (75,), np.float32)
    assert env.state_space == spaces.Box(0.0, 1.0, (300,), np.float32)
    assert env.action_space == spaces.Discrete(6)
    assert env.possible_agents == [f"predator_{i}" for i in range(8)]
    step = env.reset(seed=0)
    assert step.obs.shape == (1, 8, 75) and step.obs.dtype == np.float32
    assert step.state.shape == (1, 300) and step.state.dtype == np.float32
    assert step.avail_actions.shape == (1, 8, 6)

    from depp_envs import discrete_pp_v0

    par = discrete_pp_v0.parallel_env()
    _, infos = par.reset(seed=0)
    for agent in par.possible_agents:
        assert par.observation_space(agent) is par.observation_space(agent)
        assert par.action_space(agent) is par.action_space(agent)
        assert par.action_space(agent) == spaces.Discrete(6)
        assert infos[agent]["action_mask"].dtype == np.int8 and infos[agent]["action_mask"].shape == (6,)
    assert par.state_space == spaces.Box(0.0, 1.0, (300,), np.float32)
    assert par.metadata["name"] == "discrete_pp_v0" and par.metadata["render_fps"] == 5
    assert par.metadata["render_modes"] == ["human", "rgb_array"] and par.metadata["is_parallelizable"] is True


def test_general_sizes():
    env = make(world_shape=[6, 7], agent_obs=[1, 3], n_agents=3, n_stags=2, n_hare=1, capture_action=False)
    assert env.obs_dim == (2 * 1 + 1) * (2 * 3 + 1) * 3
    assert env.state_dim == 6 * 7 * 3
    assert env.action_space == spaces.Discrete(5)
    step = env.reset(seed=1)
    assert step.obs.shape == (1, 3, 63) and step.avail_actions.shape == (1, 3, 5)


def test_max_cycles_alias():
    assert make(max_cycles=17).episode_limit == 17
    assert make(episode_limit=9, max_cycles=9).episode_limit == 9
    with pytest.raises(ValueError, match="disagree"):
        make(episode_limit=9, max_cycles=10)
    with pytest.raises(ValueError, match="episode_limit"):
        make(episode_limit=0)


@pytest.mark.parametrize("key", sorted(SPEC_REFERENCE_ONLY))
def test_reference_keys_accepted_only_at_their_default(key):
    assert REFERENCE_ONLY[key] == SPEC_REFERENCE_ONLY[key]
    make(**{key: SPEC_REFERENCE_ONLY[key]})
    with pytest.raises(ValueError, match=key):
        make(**{key: NON_DEFAULT[key]})


def test_reference_seed_key_is_ignored():
    make(seed=123)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"world_shape": [0, 10]}, "world_shape"),
        ({"world_shape": [10]}, "world_shape"),
        ({"world_shape": "10x10"}, "world_shape"),
        ({"n_agents": 0}, "n_agents"),
        ({"n_agents": 2.5}, "n_agents"),
        ({"n_stags": -1}, "n_stags"),
        ({"n_stags": 0, "n_hare": 0}, "at least one prey"),
        ({"world_shape": [4, 4], "n_agents": 8, "n_stags": 9}, "do not fit"),
        ({"agent_obs": [-1, 2]}, "agent_obs"),
        ({"capture_action": 1}, "capture_action"),
        ({"capture_action_conditions": [2]}, "capture_action_conditions"),
        ({"miscapture_punishment": float("nan")}, "miscapture_punishment"),
        ({"reward_stag": "10"}, "reward_stag"),
        ({"p_stags_rest": 1.5}, "p_stags_rest"),
        ({"p_hare_rest": -0.1}, "p_hare_rest"),
        ({"num_envs": 0}, "num_envs"),
        ({"invalid_action": "ignore"}, "invalid_action"),
        ({"render_mode": "ansi"}, "render_mode"),
    ],
)
def test_bad_configuration_raises(kwargs, message):
    with pytest.raises(ValueError, match=message):
        DiscretePredatorPrey(**kwargs)


def test_exactly_full_grid_is_allowed():
    env = make(world_shape=[3, 3], n_agents=4, n_stags=5)
    step = env.reset(seed=0)
    assert step.state.reshape(9, 3).sum() == 9


@pytest.mark.parametrize(
    "layout, message",
    [
        ({"predators": [[0, 0]], "stags": [[5, 5]]}, "must list 2 cells"),
        ({"predators": [[0, 0], [0, 0]], "stags": [[5, 5]]}, "distinct"),
        ({"predators": [[0, 0], [0, 1]], "stags": [[10, 5]]}, "outside"),
        ({"predators": [[0, 0], [0, -1]], "stags": [[5, 5]]}, "outside"),
        ({"predators": [[0, 0], [0, 1.5]], "stags": [[5, 5]]}, "pair of ints"),
        ({"predators": [[0, 0], [0, 1]]}, "needs 1 cells under 'stags'"),
        ({"predators": [[0, 0], [0, 1]], "stags": [[5, 5]], "ghosts": []}, "unknown keys"),
        ([[0, 0]], "must be a dict"),
    ],
)
def test_bad_layout_raises(layout, message):
    env = make(n_agents=2, n_stags=1)
    with pytest.raises(ValueError, match=message):
        env.reset(seed=0, options={"layout": layout})


def test_layout_applies_to_every_copy():
    env = make(num_envs=3, n_agents=2, n_stags=1)
    env.reset(seed=0, options={"layout": {"predators": [[0, 0], [9, 9]], "stags": [[4, 5]]}})
    assert env.predator_positions.tolist() == [[[0, 0], [9, 9]]] * 3
    assert env.prey_positions.tolist() == [[[4, 5]]] * 3
    assert env.prey_types.tolist() == [[0]] * 3


def test_bad_actions_raise_in_the_core():
    env = make()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros((1, 7), dtype=np.int64))
    with pytest.raises(ValueError, match="out of range"):
        env.step(np.full((1, 8), 6, dtype=np.int64))
    with pytest.raises(ValueError, match="integers"):
        env.step(np.zeros((1, 8), dtype=np.float32))
