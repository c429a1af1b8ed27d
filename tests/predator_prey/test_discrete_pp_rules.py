"""Hand-built Discrete PP scenes, one rule each (docs/reference/discrete_pp.md §4-§9, §13 traps, §14 tests 2-10 and 13).

Expected values are worked out by hand from the spec and written down here; coordinates are
(row, col) with row 0 at the top. Actions: 0 right, 1 down, 2 left, 3 up, 4 stay, 5 catch.
"""

from __future__ import annotations

import numpy as np
import pytest
from dpp_scenes import CATCH, DOWN, LEFT, RIGHT, STAY, STAY_ONLY, UP, act, obs_index, scene, state_index


def grid(state: np.ndarray, width: int = 10) -> np.ndarray:
    return state.reshape(-1, width, 3)


# --------------------------------------------------------------------------- §4 available actions
def test_corner_and_edge_masks():
    env, step = scene(predators=[[0, 0], [9, 9], [0, 5], [5, 4]], stags=[[5, 5]])
    avail = step.avail_actions[0].astype(int).tolist()
    assert avail[0] == [1, 1, 0, 0, 1, 0]  # top-left corner: right, down, stay
    assert avail[1] == [0, 0, 1, 1, 1, 0]  # bottom-right corner: left, up, stay
    assert avail[2] == [1, 1, 1, 0, 1, 0]  # top edge: no up
    # next to the stag: catch available, and the move into the stag's cell stays available
    assert avail[3] == [1, 1, 1, 1, 1, 1]


def test_catch_needs_an_orthogonal_neighbour():
    env, step = scene(predators=[[4, 4], [6, 5], [4, 6]], stags=[[5, 5]])
    avail = step.avail_actions[0]
    assert not avail[0, CATCH]  # (4, 4) is diagonal to (5, 5)
    assert avail[1, CATCH]  # (6, 5) is right below
    assert not avail[2, CATCH]  # (4, 6) diagonal
    env, step = scene(predators=[[4, 5]], hares=[[5, 5]], stags=[])
    assert step.avail_actions[0, 0, CATCH]  # a hare counts as prey too


def test_unavailable_action_raises_by_default_and_noop_maps_it_to_stay():
    env, _ = scene(predators=[[0, 0], [9, 9]], stags=[[5, 5]])
    with pytest.raises(ValueError, match="unavailable"):
        act(env, UP, STAY)  # a move off the grid
    with pytest.raises(ValueError, match="unavailable"):
        act(env, CATCH, STAY)  # catch with no prey next to it
    env, _ = scene(predators=[[0, 0], [9, 9]], stags=[[5, 5]], invalid_action="noop")
    step = act(env, UP, CATCH)
    assert env.predator_positions[0].tolist() == [[0, 0], [9, 9]]
    assert step.info["invalid_actions"].tolist() == [2]
    assert step.reward.tolist() == [0.0]


# --------------------------------------------------------------------------- §5.3 capture
@pytest.mark.parametrize("punishment", [0.0, -2.0])
def test_two_catchers_capture_and_freeze(punishment):
    env, step = scene(predators=[[5, 4], [5, 6], [5, 8]], stags=[[5, 5], [9, 9]], miscapture_punishment=punishment)
    # before: predator 2 at (5, 8) sees predator 1 at (5, 6) in window cell (2, 0)
    assert step.obs[0, 2, obs_index(2, 0, 0)] == 1.0
    step = act(env, CATCH, CATCH, STAY)
    assert step.reward.tolist() == [10.0]
    assert env.frozen[0].tolist() == [True, True, False]
    assert env.prey_alive[0].tolist() == [False, True]
    assert step.agent_alive[0].tolist() == [True, True, True]  # frozen is not dead
    # frozen predators: zero observation, stay-only mask, gone from the state and from others' windows
    assert not step.obs[0, 0].any() and not step.obs[0, 1].any()
    assert step.avail_actions[0, 0].astype(int).tolist() == STAY_ONLY
    assert step.avail_actions[0, 1].astype(int).tolist() == STAY_ONLY
    g = grid(step.state[0])
    assert g[:, :, 0].sum() == 1 and g[5, 8, 0] == 1
    assert g[5, 5, 1] == 0 and g[:, :, 1].sum() == 1  # the caught stag is gone, the other remains
    assert step.obs[0, 2, obs_index(2, 0, 0)] == 0.0
    assert step.obs[0, 2, obs_index(2, 2, 0)] == 1.0
    assert step.info["prey_caught"].tolist() == [1]
    assert step.info["frozen_agents"].tolist() == [2]
    assert step.info["miscaptures"].tolist() == [0]
    assert step.terminated.tolist() == [False]


def test_lone_catcher_next_to_two_stags_pays_twice():
    env, _ = scene(predators=[[5, 5]], stags=[[5, 4], [5, 6]], miscapture_punishment=-2.0)
    step = act(env, CATCH)
    assert step.reward.tolist() == [-4.0]
    assert step.info["miscaptures"].tolist() == [2]
    assert env.prey_alive[0].tolist() == [True, True] and env.frozen[0].tolist() == [False]


def test_lone_catcher_pays_nothing_at_p0():
    env, _ = scene(predators=[[5, 5]], stags=[[5, 4], [5, 6]])
    step = act(env, CATCH)
    assert step.reward.tolist() == [0.0]
    assert step.info["miscaptures"].tolist() == [2]


@pytest.mark.parametrize("n_catchers", [3, 4])
def test_every_adjacent_catcher_freezes(n_catchers):
    around = [[5, 4], [5, 6], [4, 5], [6, 5]][:n_catchers]
    env, _ = scene(predators=[*around, [0, 0]], stags=[[5, 5], [9, 9]], miscapture_punishment=-2.0)
    step = act(env, *([CATCH] * n_catchers), STAY)
    assert step.reward.tolist() == [10.0]
    assert env.frozen[0].tolist() == [True] * n_catchers + [False]
    assert step.info["frozen_agents"].tolist() == [n_catchers]


def test_adjacent_non_catcher_does_not_freeze():
    env, _ = scene(predators=[[5, 4], [5, 6], [4, 5]], stags=[[5, 5], [9, 9]])
    step = act(env, CATCH, CATCH, STAY)
    assert step.reward.tolist() == [10.0]
    assert env.frozen[0].tolist() == [True, True, False]


def test_predator_frozen_by_an_earlier_prey_no_longer_counts():
    # A (5,5) touches S1 (5,4) and S2 (5,6); B (4,4) touches only S1, C (4,6) only S2. All catch.
    # Whichever stag goes first is caught (A + its partner freeze); the other then has one catcher
    # left: a miscapture. Either way: R = 10 + p, one stag caught, two predators frozen.
    env, _ = scene(predators=[[5, 5], [4, 4], [4, 6], [0, 0]], stags=[[5, 4], [5, 6]], miscapture_punishment=-2.0, num_envs=40)
    step = act(env, CATCH, CATCH, CATCH, STAY)
    assert step.reward.tolist() == [8.0] * 40
    assert step.info["miscaptures"].tolist() == [1] * 40
    outcomes = set()
    for frozen, alive in zip(env.frozen.tolist(), env.prey_alive.tolist()):
        assert frozen in ([True, True, False, False], [True, False, True, False])
        assert alive == ([False, True] if frozen[1] else [True, False])
        outcomes.add(tuple(alive))
    assert outcomes == {(False, True), (True, False)}  # both prey orders occur


def test_hare_needs_one_catcher():
    env, _ = scene(predators=[[5, 4], [0, 0]], stags=[[9, 9]], hares=[[5, 5]], miscapture_punishment=-2.0)
    step = act(env, CATCH, STAY)
    assert step.reward.tolist() == [1.0]
    assert env.frozen[0].tolist() == [True, False]
    assert env.prey_alive[0].tolist() == [True, False]


def test_capture_terminal_ends_the_episode():
    env, _ = scene(predators=[[5, 4], [5, 6], [0, 0]], stags=[[5, 5], [9, 9]], capture_terminal=True)
    step = act(env, CATCH, CATCH, STAY)
    assert step.terminated.tolist() == [True] and step.truncated.tolist() == [False]


def test_capture_without_capture_action():
    # capture_action=False: a stag is caught when it has at most capture_conditions[0] = 0 free moves
    # and a predator next to it; every adjacent active predator freezes
    env, step = scene(predators=[[0, 1], [1, 0], [9, 9]], stags=[[0, 0], [5, 5]], capture_action=False)
    assert step.avail_actions.shape == (1, 3, 5)
    step = act(env, STAY, STAY, STAY)
    assert step.reward.tolist() == [10.0]
    assert env.frozen[0].tolist() == [True, True, False]
    # one free move (> 0): not captured
    env, _ = scene(predators=[[0, 1], [9, 9]], stags=[[0, 0], [5, 5]], capture_action=False)
    step = act(env, STAY, STAY)
    assert step.reward.tolist() == [0.0] and env.prey_alive[0].tolist() == [True, True]


@pytest.mark.parametrize("prevent, caught", [(True, False), (False, True)])
def test_prevent_cannibalism(prevent, caught):
    # a stag boxed in by the walls and two other stags (resting stags never move), no predator next to it
    env, _ = scene(
        predators=[[9, 9]],
        stags=[[0, 0], [0, 1], [1, 0]],
        capture_action=False,
        prevent_cannibalism=prevent,
        p_stags_rest=1.0,
    )
    step = act(env, STAY)
    assert (not env.prey_alive[0, 0]) is caught
    assert step.reward.tolist() == [10.0 if caught else 0.0]


# --------------------------------------------------------------------------- frozen predators
def test_frozen_predators_no_longer_block_and_may_only_stay():
    env, _ = scene(predators=[[5, 4], [5, 6], [6, 4]], stags=[[5, 5], [9, 9]])
    act(env, CATCH, CATCH, STAY)
    with pytest.raises(ValueError, match="unavailable"):
        act(env, RIGHT, STAY, STAY)
    act(env, STAY, STAY, UP)  # predator 2 moves into the cell where predator 0 froze
    assert env.predator_positions[0, 2].tolist() == [5, 4]


def test_frozen_predators_ignore_actions_in_noop_mode():
    env, _ = scene(predators=[[5, 4], [5, 6], [0, 0]], stags=[[5, 5], [9, 9]], invalid_action="noop")
    act(env, CATCH, CATCH, STAY)
    step = act(env, LEFT, CATCH, STAY)
    assert step.info["invalid_actions"].tolist() == [2]
    assert env.frozen[0].tolist() == [True, True, False]
    assert step.reward.tolist() == [0.0]


def test_remove_frozen_false_keeps_frozen_predators_on_the_grid():
    env, _ = scene(predators=[[5, 4], [5, 6], [6, 4], [4, 8]], stags=[[5, 5], [3, 8]], remove_frozen=False)
    step = act(env, CATCH, CATCH, STAY, STAY)
    assert step.reward.tolist() == [10.0]
    g = grid(step.state[0])
    assert g[5, 4, 0] == 1 and g[5, 6, 0] == 1  # still in the state
    assert step.avail_actions[0, 0].astype(int).tolist() == STAY_ONLY
    # predator 2 at (6, 4) sees frozen predator 0 at (5, 4) nowhere in its window
    assert step.obs[0, 2, obs_index(1, 2, 0)] == 0.0
    # a frozen predator's own observation is not zeroed: predator 1 at (5, 6) still sees predator 3
    assert step.obs[0, 1, obs_index(1, 4, 0)] == 1.0  # (4, 8) is (-1, +2) from (5, 6)
    act(env, STAY, STAY, UP, STAY)  # blocked by the frozen predator
    assert env.predator_positions[0, 2].tolist() == [6, 4]


# --------------------------------------------------------------------------- §5.2 predator moves
def test_moves_into_occupied_cells_or_walls_fail():
    env, _ = scene(predators=[[5, 5], [5, 6], [0, 0]], stags=[[4, 5]], invalid_action="noop")
    act(env, RIGHT, STAY, UP)  # into a predator, into the wall (unavailable -> stay)
    assert env.predator_positions[0].tolist() == [[5, 5], [5, 6], [0, 0]]
    env, _ = scene(predators=[[5, 5], [5, 6], [0, 0]], stags=[[4, 5]])
    act(env, UP, STAY, STAY)  # into the stag (prey only move in their own turn, later)
    assert env.predator_positions[0, 0].tolist() == [5, 5]


def test_moves_happen_and_update_the_state():
    env, _ = scene(predators=[[5, 5], [2, 2]], stags=[[9, 0]])
    step = act(env, DOWN, LEFT)
    assert env.predator_positions[0].tolist() == [[6, 5], [2, 1]]
    g = grid(step.state[0])
    assert g[6, 5, 0] == 1 and g[2, 1, 0] == 1 and g[5, 5, 0] == 0 and g[2, 2, 0] == 0


def test_earlier_mover_blocks_a_later_one():
    env, _ = scene(predators=[[5, 4], [5, 6]], stags=[[9, 9]], num_envs=40)
    act(env, RIGHT, LEFT)  # both into (5, 5)
    outcomes = set()
    for positions in env.predator_positions.tolist():
        assert positions in ([[5, 5], [5, 6]], [[5, 4], [5, 5]])
        outcomes.add(tuple(map(tuple, positions)))
    assert len(outcomes) == 2


def test_chain_depends_on_the_order_and_nobody_swaps():
    env, _ = scene(predators=[[2, 2], [2, 3], [7, 2], [7, 3]], stags=[[9, 9]], num_envs=40)
    act(env, RIGHT, RIGHT, RIGHT, LEFT)
    outcomes = set()
    for positions in env.predator_positions.tolist():
        # 0 follows 1 only if 1 moved first; 2 and 3 face each other and never swap
        assert positions[1] == [2, 4]
        assert positions[0] in ([2, 3], [2, 2])
        assert positions[2:] == [[7, 2], [7, 3]]
        outcomes.add(tuple(positions[0]))
    assert outcomes == {(2, 3), (2, 2)}


def test_reward_collision_charges_blocked_and_stationary_active_predators():
    # A stays, B catches (alone: p = 0), C moves into the stag (blocked), D moves freely
    env, _ = scene(predators=[[0, 0], [5, 4], [4, 5], [9, 9]], stags=[[5, 5]], reward_collision=-1.0)
    step = act(env, STAY, CATCH, DOWN, UP)
    assert step.reward.tolist() == [-3.0]
    env, _ = scene(predators=[[0, 0], [5, 4], [4, 5], [9, 9]], stags=[[5, 5]], reward_collision=-1.0, invalid_action="noop")
    step = act(env, UP, CATCH, DOWN, UP)  # a wall move executed as stay costs too
    assert step.reward.tolist() == [-3.0] and step.info["invalid_actions"].tolist() == [1]


def test_reward_collision_spares_frozen_predators():
    env, _ = scene(predators=[[5, 4], [5, 6], [0, 0]], stags=[[5, 5], [9, 9]], reward_collision=-1.0)
    step = act(env, CATCH, CATCH, RIGHT)
    assert step.reward.tolist() == [10.0 - 2.0]  # both catchers were active while moving
    step = act(env, STAY, STAY, RIGHT)
    assert step.reward.tolist() == [0.0]


def test_reward_time_is_added_every_step():
    env, _ = scene(predators=[[0, 0], [9, 9]], stags=[[5, 5]], reward_time=-0.1)
    for _ in range(10):
        step = act(env, STAY, STAY)
        assert step.reward.tolist() == [-0.1]


# --------------------------------------------------------------------------- §5.3 prey moves
def _one_step_prey_cells(predators, stag, copies=1500, actions=None, **kwargs):
    env, _ = scene(predators=predators, stags=[stag], num_envs=copies, seed=11, **kwargs)
    act(env, *(actions or [STAY] * len(predators)))
    return [tuple(p) for p in env.prey_positions[:, 0].tolist()]


def test_prey_with_one_free_neighbour_always_takes_it():
    cells = _one_step_prey_cells([[0, 1], [9, 9]], [0, 0])
    assert set(cells) == {(1, 0)}


def test_prey_with_no_free_neighbour_stays():
    cells = _one_step_prey_cells([[0, 1], [1, 0]], [0, 0])
    assert set(cells) == {(0, 0)}


def test_predators_move_before_prey():
    # the stag's only free neighbour (1, 0) is taken by predator 1 in the predator phase of the same step
    cells = _one_step_prey_cells([[0, 1], [2, 0]], [0, 0], actions=[STAY, UP])
    assert set(cells) == {(0, 0)}


@pytest.mark.parametrize(
    "predators, expected",
    [
        ([[5, 4], [4, 5]], {(5, 6), (6, 5)}),
        ([[5, 4], [0, 0]], {(5, 6), (6, 5), (4, 5)}),
        ([[0, 0]], {(5, 6), (6, 5), (5, 4), (4, 5)}),
    ],
)
def test_prey_moves_uniformly_over_free_neighbours(predators, expected):
    copies = 2400
    cells = _one_step_prey_cells(predators, [5, 5], copies=copies)
    assert set(cells) == expected  # never stays while a neighbour is free
    for cell in expected:
        share = cells.count(cell) / copies
        assert abs(share - 1 / len(expected)) < 0.05, (cell, share)


def test_resting_prey_never_moves_at_p_rest_1():
    cells = _one_step_prey_cells([[0, 0]], [5, 5], p_stags_rest=1.0)
    assert set(cells) == {(5, 5)}


def test_resting_probability_is_respected():
    copies = 2400
    cells = _one_step_prey_cells([[0, 0]], [5, 5], copies=copies, p_stags_rest=0.25)
    assert abs(cells.count((5, 5)) / copies - 0.25) < 0.04


# --------------------------------------------------------------------------- §6 episode end, §9 maximum return
GROUPS = {  # stag: its two catchers, each catcher next to that stag only
    (1, 1): [[1, 0], [1, 2]],
    (1, 5): [[1, 4], [1, 6]],
    (4, 2): [[4, 1], [4, 3]],
    (0, 9): [[0, 8], [1, 9]],  # boxed into the corner: it cannot run away while its catchers wait
}
BYSTANDERS = [[8, 0], [8, 4], [9, 6], [8, 8]]  # four more stags, three or more cells from every catcher


@pytest.mark.parametrize("punishment", [0.0, -2.0])
def test_four_scripted_captures_reach_the_maximum_return_40(punishment):
    predators = [cell for pair in GROUPS.values() for cell in pair]
    stags = [list(s) for s in GROUPS] + BYSTANDERS
    env, _ = scene(predators=predators, stags=stags, miscapture_punishment=punishment)
    assert env.n_agents == 8 and env.config.n_stags == 8
    step = act(env, *([CATCH] * 6), STAY, STAY)  # three pairs catch, the corner pair waits
    assert step.reward.tolist() == [30.0]
    assert step.terminated.tolist() == [False] and step.info["frozen_agents"].tolist() == [6]
    step = act(env, *([STAY] * 6), CATCH, CATCH)
    assert step.reward.tolist() == [10.0]
    assert step.terminated.tolist() == [True] and step.truncated.tolist() == [False]
    assert step.info["episode_return"].tolist() == [40.0]
    assert step.info["prey_caught"].tolist() == [4] and step.info["frozen_agents"].tolist() == [8]


def test_episode_ends_when_the_last_predator_freezes():
    env, _ = scene(predators=[[5, 4], [5, 6]], stags=[[5, 5], [9, 9]])
    step = act(env, CATCH, CATCH)
    assert step.terminated.tolist() == [True]  # a stag is left, but nobody can catch it
    assert env.prey_alive[0].tolist() == [False, True]


def test_episode_ends_when_the_last_prey_is_caught():
    env, _ = scene(predators=[[5, 4], [5, 6], [0, 0]], stags=[[5, 5]])
    step = act(env, CATCH, CATCH, STAY)
    assert step.terminated.tolist() == [True] and env.frozen[0].tolist() == [True, True, False]


def test_termination_wins_over_truncation_on_the_last_step():
    env, _ = scene(predators=[[5, 4], [5, 6]], stags=[[5, 5]], episode_limit=1, autoreset=False)
    step = act(env, CATCH, CATCH)
    assert step.terminated.tolist() == [True] and step.truncated.tolist() == [False]


def test_all_stay_runs_exactly_200_steps_and_truncates():
    env, step = scene(predators=[[r, 0] for r in range(8)], stags=[[r, 9] for r in range(8)], autoreset=False)
    for t in range(1, 201):
        step = act(env, *([STAY] * 8))
        assert step.truncated.tolist() == [t == 200]
        assert step.terminated.tolist() == [False]
    assert env.step_count.tolist() == [200]


# --------------------------------------------------------------------------- §7-8 observation and state layout
def test_observation_and_state_indexing():
    env, step = scene(predators=[[0, 0], [1, 2], [9, 9]], stags=[[2, 1]], hares=[[0, 1]])
    obs = step.obs[0]
    # observer 0 at (0, 0): window rows -2..2, cols -2..2
    expected0 = {obs_index(2, 2, 0), obs_index(3, 4, 0), obs_index(4, 3, 1), obs_index(2, 3, 2)}
    assert set(np.flatnonzero(obs[0]).tolist()) == expected0
    assert [obs_index(2, 2, 0), obs_index(3, 4, 0), obs_index(4, 3, 1), obs_index(2, 3, 2)] == [36, 57, 70, 41]
    # observer 1 at (1, 2): predator 0 at (-1, -2), stag at (+1, -1), hare at (-1, -1)
    assert set(np.flatnonzero(obs[1]).tolist()) == {36, 15, 49, 20}
    # observer 2 at (9, 9) sees only itself; the cells beyond the walls are zeros
    assert np.flatnonzero(obs[2]).tolist() == [36]
    assert np.all((obs == 0) | (obs == 1))
    state = step.state[0]
    assert (
        set(np.flatnonzero(state).tolist())
        == {
            state_index(0, 0, 0),
            state_index(1, 2, 0),
            state_index(9, 9, 0),
            state_index(2, 1, 1),
            state_index(0, 1, 2),
        }
        == {0, 36, 297, 64, 5}
    )
    assert step.avail_actions[0, 0, CATCH] and not step.avail_actions[0, 1, CATCH]


def test_accessors_and_grid():
    env, _ = scene(predators=[[3, 3], [3, 5]], stags=[[3, 4]], hares=[[7, 7]])
    assert env.predator_positions.shape == (1, 2, 2)
    assert env.prey_types.tolist() == [[0, 1]]
    g = env.grid[0]
    assert g.shape == (10, 10, 3) and g.dtype == np.uint8
    assert g[3, 3, 0] == g[3, 5, 0] == g[3, 4, 1] == g[7, 7, 2] == 1 and g.sum() == 4
    act(env, CATCH, CATCH)
    assert env.prey_positions[0, 0].tolist() == [3, 4]  # a dead prey keeps the cell where it was caught
    assert env.predator_positions[0].tolist() == [[3, 3], [3, 5]]  # frozen ones keep their cell
    assert env.frozen.tolist() == [[True, True]]
