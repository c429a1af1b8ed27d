"""Every class of bad input in docs/env_contract.md ("Bad input") and the error it gets.

Each test is one row of that table; the messages are asserted word for word where the table
quotes them, so a check that goes missing or changes its wording fails here.
"""

from __future__ import annotations

import re

import gymnasium as gym
import numpy as np
import pytest

import depp_envs
import matrix_games  # noqa: F401  (registers the matrix-game ids)
from depp_envs.battle.data.maps import MAX_UNITS_PER_SIDE
from depp_envs.battle.smac import StarCraft2Env

BATTLE = "depp/Battle-3m-v0"
CUSTOM = "depp/Battle-custom-v0"
DISCRETE_PP = "depp/DiscretePP-v0"
CONTINUOUS_PP = "depp/ContinuousPP-3a-v0"
MATRIX = "matrix_games/Custom-v0"

MAP = {
    "allies": [{"point": [10, 16], "units": {"marine": 3}}],
    "enemies": [{"point": [22, 16], "units": {"marine": 3}}],
    "limit": 60,
}


def build(env_id: str, **kwargs):
    return depp_envs.make_batched(env_id, num_envs=1, **kwargs)


# ---------------------------------------------------------------------------------------------- configuration


@pytest.mark.parametrize(
    "env_id, key, value, message",
    [
        (BATTLE, "reward_win", float("nan"), "battle: reward_win must be a finite number, got nan"),
        (BATTLE, "reward_death_value", float("inf"), "battle: reward_death_value must be a finite number, got inf"),
        (BATTLE, "move_amount", float("nan"), "battle: move_amount must be a finite number > 0, got nan"),
        (DISCRETE_PP, "reward_stag", float("nan"), "discrete_pp: reward_stag must be a finite number, got nan"),
        (CONTINUOUS_PP, "agent_view_radius", float("inf"), "continuous_pp: agent_view_radius must be a finite number >= 0, got inf"),
    ],
)
def test_non_finite_numbers_are_refused(env_id, key, value, message):
    with pytest.raises(ValueError, match=f"^{message}$"):
        build(env_id, **{key: value})


@pytest.mark.parametrize(
    "env_id, key, value, message",
    [
        (BATTLE, "reward_scale_rate", 0, "battle: reward_scale_rate must be a finite number > 0, got 0"),
        (BATTLE, "reward_negative_scale", -0.5, "battle: reward_negative_scale must be a finite number >= 0, got -0.5"),
        (BATTLE, "step_mul", 0, "battle: step_mul must be an int >= 1, got 0"),
        (BATTLE, "episode_limit", 0, "battle: episode_limit must be an int >= 1, got 0"),
        (BATTLE, "window_size_x", -5, "battle: window_size_x must be an int >= 1, got -5"),
        (DISCRETE_PP, "p_stags_rest", 1.5, r"discrete_pp: p_stags_rest must be a finite number >= 0 and <= 1, got 1.5"),
        (DISCRETE_PP, "n_agents", 0, "discrete_pp: n_agents must be an int >= 1, got 0"),
        (CONTINUOUS_PP, "n_prey", 0, "continuous_pp: n_prey must be an int >= 1, got 0"),
    ],
)
def test_numbers_out_of_range_are_refused(env_id, key, value, message):
    with pytest.raises(ValueError, match=f"^{message}$"):
        build(env_id, **{key: value})


def test_rewards_that_would_divide_by_zero_are_refused_at_construction():
    # unchecked, each would build and then give inf / NaN rewards at the first step
    with pytest.raises(ValueError, match="reward_scale_rate"):
        depp_envs.make(BATTLE, reward_scale_rate=0)
    with pytest.raises(ValueError, match=r"with reward_scale=True the maximal reward .* must be > 0, got 0"):
        depp_envs.make(BATTLE, reward_death_value=-15, reward_win=-90)  # 3 x -15 - 90 + 135 HP = 0
    assert depp_envs.make_batched(BATTLE, num_envs=1, reward_death_value=-15, reward_win=-90, reward_scale=False).max_reward == 0


def test_one_battle_source_at_a_time():
    with pytest.raises(ValueError, match=r"give one battle: map and map_name='3m'"):
        depp_envs.make(BATTLE, map=MAP)
    assert build(CUSTOM, map=MAP).map_name == "custom"


def test_numpy_strings_and_huge_ints_get_the_usual_answers():
    assert build(BATTLE, difficulty=np.str_("7"), invalid_action=np.str_("noop")).invalid_action == "noop"
    with pytest.raises(ValueError, match=r"battle: reward_win must be a finite number, got 10{400}"):
        build(BATTLE, reward_win=10**400)


@pytest.mark.parametrize(
    "env_id, key, value, message",
    [
        (BATTLE, "obs_last_action", 1, "battle: obs_last_action must be True or False, got 1"),
        (BATTLE, "reward_win", True, "battle: reward_win must be a finite number, got True"),
        (BATTLE, "reward_win", "200", "battle: reward_win must be a finite number, got '200'"),
        (BATTLE, "step_mul", 2.5, "battle: step_mul must be an int >= 1, got 2.5"),
        (BATTLE, "replay_dir", 3, "battle: replay_dir must be a string, got 3"),
        (DISCRETE_PP, "capture_terminal", "yes", "discrete_pp: capture_terminal must be True or False, got 'yes'"),
        (DISCRETE_PP, "autoreset", 1, "discrete_pp: autoreset must be True or False, got 1"),
        (CONTINUOUS_PP, "render_view_radius", "x", "continuous_pp: render_view_radius must be True or False, got 'x'"),
    ],
)
def test_values_of_the_wrong_type_are_refused(env_id, key, value, message):
    with pytest.raises(ValueError, match=f"^{message}$"):
        build(env_id, **{key: value})


def test_numpy_scalars_count_as_the_python_type_they_hold():
    env = build(BATTLE, step_mul=np.int64(8), reward_win=np.float32(200.0), obs_last_action=np.bool_(True))
    assert env.step_mul == 8 and type(env.step_mul) is int
    assert env.reward_win == 200.0 and type(env.reward_win) is float


@pytest.mark.parametrize(
    "env_id, key, value, message",
    [
        (BATTLE, "positive_reward_mode", "square", "battle: positive_reward_mode must be one of 'abs', 'clip', got 'square'"),
        (BATTLE, "difficulty", 7, "battle: difficulty must be one of '1', '2', '3', '4', '5', '6', '7', '8', '9', 'A', got 7"),
        (DISCRETE_PP, "invalid_action", "skip", "discrete_pp: invalid_action must be one of 'raise', 'noop', got 'skip'"),
    ],
)
def test_unknown_choices_are_refused(env_id, key, value, message):
    with pytest.raises(ValueError, match=f"^{message}$"):
        build(env_id, **{key: value})


def test_unknown_configuration_keys_list_the_allowed_ones():
    with pytest.raises(ValueError, match=r"unknown configuration key\(s\) \['obs_colour'\]; allowed keys: .*reward_win"):
        depp_envs.make(BATTLE, obs_colour=True)


@pytest.mark.parametrize(
    "change, message",
    [
        ({"allies": [{"units": {"marine": 1}}]}, r"allies\[0\] must be a dict with exactly the keys 'point' and 'units'"),
        ({"allies": [{"point": [float("nan"), 16], "units": {"marine": 1}}]}, "lies outside the map"),
        ({"enemy_order": {"kind": "random_point", "point": [9, 16], "span": [float("nan"), 0]}}, "two finite numbers >= 0"),
        ({"terrain": 5}, "'terrain' must be a layout name or a grid of 32 strings, got 5"),
        ({"limit": 2.5}, "'limit' must be a positive int"),
    ],
)
def test_custom_map_fields_are_checked(change, message):
    with pytest.raises(ValueError, match=message):
        build(CUSTOM, map={**MAP, **change})


def test_unit_counts_are_bounded_per_side():
    big = {"point": [22, 16], "units": {"zergling": MAX_UNITS_PER_SIDE}}
    assert build(CUSTOM, map={**MAP, "enemies": [big]}).n_enemies == MAX_UNITS_PER_SIDE
    with pytest.raises(ValueError, match=r"the count of 'zergling' must be an int in \[1, 128\], got 100000000"):
        build(CUSTOM, map={**MAP, "enemies": [{"point": [22, 16], "units": {"zergling": 10**8}}]})
    two = [big, {"point": [22, 8], "units": {"marine": 1}}]
    with pytest.raises(ValueError, match="'enemies' has 129 units; a side may have at most 128"):
        build(CUSTOM, map={**MAP, "enemies": two})


def test_static_structures_are_enemies_only():
    # as an enemy the Spine Crawler works (2s_vs_1sc); as an ally it would be an agent without agent features
    assert build("depp/Battle-2s_vs_1sc-v0").n_enemies == 1
    allies = [{"point": [10, 16], "units": {"marine": 2, "spine_crawler": 1}}]
    with pytest.raises(ValueError, match="'spine_crawler' is a static structure and can only be an enemy"):
        build(CUSTOM, map={**MAP, "allies": allies, "races": ["Z", "T"]})


@pytest.mark.parametrize(
    "payoff",
    [[[True, 0], [0, 1]], [["1", "0"], ["0", "1"]], [[1, 2j], [0, 1]], [[1, 0], [0]], np.array([[True, False], [False, True]])],
    ids=["bools", "strings", "complex", "ragged", "bool-array"],
)
def test_payoff_entries_must_be_real_numbers(payoff):
    with pytest.raises(ValueError, match="^payoff: "):
        build(MATRIX, payoff=payoff)


def test_payoff_entries_must_be_finite():
    with pytest.raises(ValueError, match="payoff: all entries must be finite numbers"):
        build(MATRIX, payoff=[[1.0, float("nan")], [0.0, 1.0]])
    with pytest.raises(ValueError, match="payoff: k must be a finite number, got nan"):
        build(MATRIX, payoff="penalty", k=float("nan"))


# ---------------------------------------------------------------------------------------------- actions


def _views():
    """(name, step with the joint action ``a`` as a list) for the batched core and every adapter of 3m."""
    core = depp_envs.make_batched(BATTLE, num_envs=1, seed=0)
    core.reset(seed=0)
    pz = depp_envs.make(BATTLE)
    pz.reset(seed=0)
    joint = gym.make(BATTLE)
    joint.reset(seed=0)
    gymma = gym.make("depp-gymma/Battle-3m-v0")
    gymma.reset(seed=0)
    vector = gym.make_vec(BATTLE, num_envs=1, vectorization_mode="vector_entry_point")
    vector.reset(seed=0)
    smac = StarCraft2Env("3m")
    smac.reset()
    return {
        "core": lambda a: core.step([a]),
        "pettingzoo": lambda a: pz.step(dict(zip(pz.possible_agents, a))),
        "joint gymnasium": lambda a: joint.step(a),
        "gymma": lambda a: gymma.step(tuple(a)),
        "vector": lambda a: vector.step([a]),
        "smac": lambda a: smac.step(a),
    }


@pytest.mark.parametrize(
    "bad, message",
    [
        (True, "battle: discrete actions must be integers, got dtype bool"),
        (1.5, "battle: discrete actions must be integers, got dtype float64"),
        ("1", "battle: discrete actions must be integers, got dtype <U"),
        (1 + 0j, "battle: discrete actions must be integers, got dtype complex128"),
        (2**70, r"battle: action 1180591620717411303424 of agent 'marine_0' \(copy 0\) is out of range; actions are 0..8"),
        (9, r"battle: action 9 of agent 'marine_0' \(copy 0\) is out of range; actions are 0..8"),
        (-1, r"battle: action -1 of agent 'marine_0' \(copy 0\) is out of range; actions are 0..8"),
    ],
    ids=["bool", "float", "string", "complex", "beyond-int64", "too-big", "negative"],
)
def test_every_view_refuses_a_bad_discrete_action_with_the_core_message(bad, message):
    views = _views()
    for step in views.values():
        with pytest.raises(ValueError, match=f"^{message}"):
            step([bad, 1, 1])
        step([1, 1, 1])  # the view still works
    assert set(views) == {"core", "pettingzoo", "joint gymnasium", "gymma", "vector", "smac"}


def test_a_refused_action_changes_nothing():
    refused, clean = (depp_envs.make_batched(BATTLE, num_envs=1) for _ in range(2))
    refused.reset(seed=4), clean.reset(seed=4)
    with pytest.raises(ValueError):
        refused.step([[9, 1, 1]])
    a, b = refused.step([[1, 1, 1]]), clean.step([[1, 1, 1]])
    assert np.array_equal(a.obs, b.obs) and np.array_equal(a.state, b.state) and a.reward[0] == b.reward[0]


def test_the_pettingzoo_view_names_the_agent_and_the_value():
    pz = depp_envs.make(BATTLE)
    pz.reset(seed=0)
    with pytest.raises(ValueError, match=r"got dtype float64 \(agent 'marine_1' sent 0.5\)"):
        pz.step({"marine_0": 1, "marine_1": 0.5, "marine_2": 1})


def test_the_smac_view_takes_whole_number_floats_as_smac_does():
    smac = StarCraft2Env("3m")
    smac.reset()
    reward, terminated, info = smac.step(np.ones(3, dtype=np.float32))  # SMAC's int(a)
    assert terminated is False and "battle_won" in info


def test_wrong_shapes_are_refused():
    core = depp_envs.make_batched(BATTLE, num_envs=2, seed=0)
    core.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions must have shape \(num_envs=2, n_agents=3\), got \(3,\)"):
        core.step(np.ones(3, dtype=np.int64))
    gymma = gym.make("depp-gymma/Battle-3m-v0")
    gymma.reset(seed=0)
    with pytest.raises(ValueError, match=r"expected 3 actions \(one per agent\), got 1"):
        gymma.step(1)
    pz = depp_envs.make(BATTLE)
    pz.reset(seed=0)
    with pytest.raises(ValueError, match="must be an integer scalar"):
        pz.step({a: [1, 1] for a in pz.agents})


@pytest.mark.parametrize(
    "value, message",
    [
        (np.array([True, False]), "continuous actions must be real numbers \\(ints or floats\\), got dtype bool"),
        (np.array(["0.1", "0.2"]), "continuous actions must be real numbers \\(ints or floats\\), got dtype <U3"),
        (np.array([0.1 + 1j, 0.2]), "continuous actions must be real numbers \\(ints or floats\\), got dtype complex128"),
        (np.array([np.nan, 0.0]), "continuous actions must be finite"),
        (np.array([1.5, 0.0]), "outside \\[-1.0, 1.0\\]; pass clip_actions=True"),
    ],
    ids=["bool", "string", "complex", "nan", "outside-box"],
)
def test_continuous_actions_are_refused_alike_in_the_core_and_pettingzoo(value, message):
    core = depp_envs.make_batched(CONTINUOUS_PP, num_envs=1, seed=0)
    core.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        core.step(np.broadcast_to(value, (1, core.n_agents, 2)))
    pz = depp_envs.make(CONTINUOUS_PP)
    pz.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        pz.step({a: value for a in pz.agents})


def test_actions_for_unknown_agents_are_an_error_and_for_dead_agents_ignored():
    pz = depp_envs.make(BATTLE)
    pz.reset(seed=0)
    stop = {a: 1 for a in pz.agents}
    with pytest.raises(ValueError, match=r"actions given for unknown agent\(s\) \['zergling_0'\]"):
        pz.step({**stop, "zergling_0": 1})
    # play random available actions until an ally has died; its action is then ignored (PettingZoo's rule)
    rng = np.random.default_rng(0)
    infos = pz.reset(seed=0)[1]
    for _ in range(500):
        actions = {a: int(rng.choice(np.flatnonzero(infos[a]["action_mask"]))) for a in pz.agents}
        _, _, terminations, truncations, infos = pz.step(actions)
        if not pz.agents:
            infos = pz.reset(seed=int(rng.integers(1000)))[1]
            continue
        dead = [a for a in pz.possible_agents if a not in pz.agents]
        if dead:
            actions = {a: int(np.flatnonzero(infos[a]["action_mask"])[0]) for a in pz.agents}
            actions[dead[0]] = 4  # a move order for a dead unit: ignored, not an error
            pz.step(actions)
            return
    pytest.fail("no ally died in 500 random steps")


# ---------------------------------------------------------------------------------------------- seeds


@pytest.mark.parametrize("seed", [np.int64(3), np.int32(3), np.uint8(3)], ids=["int64", "int32", "uint8"])
def test_numpy_integer_seeds_work_everywhere(seed):
    reference = depp_envs.make_batched(BATTLE, num_envs=1).reset(seed=3).obs[0]
    assert np.array_equal(depp_envs.make_batched(BATTLE, num_envs=1).reset(seed=seed).obs[0], reference)
    pz = depp_envs.make(BATTLE)
    assert np.array_equal(np.stack(list(pz.reset(seed=seed)[0].values())), reference)
    assert np.array_equal(gym.make(BATTLE).reset(seed=seed)[0], reference)
    assert np.array_equal(np.stack(gym.make("depp-gymma/Battle-3m-v0").reset(seed=seed)[0]), reference)
    vector = gym.make_vec(BATTLE, num_envs=1, vectorization_mode="vector_entry_point")
    assert np.array_equal(vector.reset(seed=seed)[0][0], reference)


@pytest.mark.parametrize("seed", [-1, True, 2.5, "3"])
def test_bad_seeds_are_refused_in_every_view(seed):
    resets = {
        "battle core": depp_envs.make_batched(BATTLE, num_envs=1).reset,
        "discrete pp core": depp_envs.make_batched(DISCRETE_PP, num_envs=1).reset,
        "pettingzoo": depp_envs.make(BATTLE).reset,
        "joint gymnasium": gym.make(BATTLE).reset,
        "gymma": gym.make("depp-gymma/Battle-3m-v0").reset,
        "vector": gym.make_vec(BATTLE, num_envs=1, vectorization_mode="vector_entry_point").reset,
    }
    for reset in resets.values():
        with pytest.raises(ValueError, match=rf"seed must be None or an int >= 0, got {re.escape(repr(seed))}"):
            reset(seed=seed)
