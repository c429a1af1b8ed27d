"""The heuristic prey (docs/reference/continuous_pp.md §5; tests 5-6): flee to the best sampled point, unscaled force.

The prey force of the last step is ``env.prey_forces`` and the candidate point it chose is the
prey's position at the start of that step plus the force (docs/reference/continuous_pp.md §5.6: the force is the offset).
"""

from __future__ import annotations

import numpy as np
import pytest

from depp_envs.continuous_pp import ContinuousPredatorPrey
from depp_envs.continuous_pp.prey import HeuristicPrey

R_CATCH = 0.125  # predator radius 0.075 + prey radius 0.05


def _rest(env):
    return np.zeros((env.num_envs, env.n_predators, 2), dtype=np.float32)


def _chosen_points(env, start_positions):
    """[B, M, 2] candidate points chosen at the last step (start position + force)."""
    N, M = env.n_predators, env.n_prey
    return start_positions[:, N : N + M] + env.prey_forces


# --------------------------------------------------------------------------- direction


def test_prey_flees_west_from_a_predator_to_the_east():
    B = 500
    env = ContinuousPredatorPrey(n_predators=1, n_prey=1, n_landmarks=0, num_envs=B)
    rng = np.random.default_rng(1)
    prey = rng.uniform(-1, 1, (B, 1, 2))
    env.reset(seed=123, options={"layout": {"prey": prey, "predators": prey + [0.5, 0.0]}})
    env.step(_rest(env))
    force = env.prey_forces[:, 0]
    assert np.mean(force[:, 0] < 0.0) >= 0.99  # nearly all copies (each copy has its own seed)


def test_prey_flees_from_a_far_predator_with_a_long_offset():
    B = 1000
    env = ContinuousPredatorPrey(n_predators=1, n_prey=1, n_landmarks=0, num_envs=B)
    rng = np.random.default_rng(2)
    angle = rng.uniform(0, 2 * np.pi, B)
    prey = rng.uniform(-1, 1, (B, 1, 2))
    predator = prey + 10.0 * np.stack([np.cos(angle), np.sin(angle)], axis=1)[:, None, :]
    env.reset(seed=7, options={"layout": {"prey": prey, "predators": predator}})
    env.step(_rest(env))
    force = env.prey_forces[:, 0]
    away = (prey - predator)[:, 0]
    assert np.all(np.sum(force * away, axis=1) > 0.0)  # positive dot product with p_q - p_c
    norm = np.linalg.norm(force, axis=1)
    assert np.all(norm <= 1.0 + 1e-6)
    # best of 100 points of the unit disk: the largest projection on a direction is below 0.75 with
    # probability (1 - 0.0721)^100 = 6e-4 (circular-segment area beyond 0.75 is 0.2266 of pi)
    assert np.mean(norm < 0.7) <= 0.01


def test_closest_predator_is_the_one_fled():
    # predator 0 at distance 0.6 to the north, predator 1 at distance 3 to the south-east: the
    # prey flees the closest one (north), so its force points south
    env = ContinuousPredatorPrey(n_predators=2, n_prey=1, n_landmarks=0, num_envs=200)
    env.reset(seed=4, options={"layout": {"prey": [[0.0, 0.0]], "predators": [[0.0, 0.6], [2.1, -2.1]]}})
    env.step(_rest(env))
    assert np.mean(env.prey_forces[:, 0, 1] < 0.0) >= 0.99


# --------------------------------------------------------------------------- validity


def _surrounded_run(n_copies: int, seed: int, steps: int):
    """Predators placed close around the prey in every copy: many candidates are invalid."""
    env = ContinuousPredatorPrey(scenario="3a", num_envs=n_copies, clip_actions=True)
    rng = np.random.default_rng(seed)
    prey = rng.uniform(-1, 1, (n_copies, 1, 2))
    angle = rng.uniform(0, 2 * np.pi, (n_copies, 3))
    radius = rng.uniform(0.15, 0.7, (n_copies, 3))
    predators = prey + radius[..., None] * np.stack([np.cos(angle), np.sin(angle)], axis=-1)
    env.reset(seed=seed, options={"layout": {"prey": prey, "predators": predators}})
    fallback = 0
    for _ in range(steps):
        start = env.positions.copy()
        env.step(rng.uniform(-1, 1, (n_copies, 3, 2)).astype(np.float32))
        fallback += env.prey.fallback_rows
        yield env, start
    assert fallback > 0, "the scenes never exercised the invalidation rule"


def test_chosen_points_never_touch_a_predator():
    checked = 0
    for env, start in _surrounded_run(400, seed=11, steps=12):
        force = env.prey_forces  # [B, 1, 2]
        points = _chosen_points(env, start)  # [B, 1, 2]
        gaps = np.linalg.norm(points[:, :, None, :] - start[:, None, :3, :], axis=-1)  # [B, 1, 3]
        moved = np.linalg.norm(force, axis=-1) > 0
        assert np.all(gaps[moved].min(axis=-1) >= R_CATCH - 1e-12)
        assert np.all(np.linalg.norm(force, axis=-1) <= 1.0 + 1e-6)
        checked += int(moved.sum())
    assert checked > 4000


def test_all_candidates_invalid_gives_zero_force():
    # a 13 x 13 grid of predators with spacing 0.17 covers [-1.02, 1.02]^2 within 0.17 / sqrt(2)
    # = 0.1202 < 0.125: every candidate point of a prey at the origin touches a predator
    grid = np.arange(-6, 7) * 0.17
    predators = np.stack(np.meshgrid(grid, grid), axis=-1).reshape(-1, 2)
    env = ContinuousPredatorPrey(n_predators=len(predators), n_prey=1, n_landmarks=0, num_envs=3)
    env.reset(seed=0, options={"layout": {"predators": predators, "prey": [[0.01, 0.02]]}})
    env.step(np.zeros((3, len(predators), 2), dtype=np.float32))
    np.testing.assert_array_equal(env.prey_forces, 0.0)


def test_prey_ignores_landmarks_and_other_prey():
    # the same seed gives the same samples: moving a landmark and the other prey onto the flight
    # path (west of prey 0, which flees the predator to its east) must not change prey 0's force
    def first_force(others):
        env = ContinuousPredatorPrey(n_predators=1, n_prey=2, n_landmarks=1, num_envs=50)
        prey = [[0.0, 0.0], others[0]]
        env.reset(seed=9, options={"layout": {"predators": [[0.5, 0.0]], "prey": prey, "landmarks": [others[1]]}})
        env.step(np.zeros((50, 1, 2), dtype=np.float32))
        return env.prey_forces[:, 0].copy()

    far = first_force([(40.0, 40.0), (-40.0, 40.0)])
    near = first_force([(-0.8, 0.0), (-0.6, 0.3)])
    np.testing.assert_array_equal(far, near)
    assert np.mean(far[:, 0] < -0.19) >= 0.99  # and it does flee west, across them


# --------------------------------------------------------------------------- against a brute force


def _brute_force(prey, predators, u, v):
    """Spec §5 literally, in float64, for one prey: returns (chosen offset or None, best valid score)."""
    rho = np.sqrt(u.astype(np.float64))
    theta = 2 * np.pi * v.astype(np.float64)
    offsets = np.stack([rho * np.cos(theta), rho * np.sin(theta)], axis=1)
    points = prey + offsets
    closest = predators[np.argmin(np.linalg.norm(predators - prey, axis=1))]
    score = np.linalg.norm(points - closest, axis=1)
    to_predators = np.linalg.norm(points[:, None, :] - predators[None], axis=2)
    return offsets, score, to_predators


@pytest.mark.parametrize("n_predators, n_prey", [(3, 1), (9, 3)])
def test_choice_is_the_best_valid_candidate(n_predators, n_prey):
    B, S = 300, 100
    rng = np.random.default_rng(n_predators)
    prey_pos = rng.uniform(-1, 1, (B, n_prey, 2))
    pred_pos = prey_pos[:, :1] + rng.uniform(-0.9, 0.9, (B, n_predators, 2))
    delta = (prey_pos[:, :, None, :] - pred_pos[:, None, :, :]).transpose(3, 1, 2, 0)  # [2, M, N, B]
    dist = np.sqrt(delta[0] ** 2 + delta[1] ** 2)
    uniforms = rng.random((B, 2 * n_prey * S), dtype=np.float32)
    out = np.zeros((2, n_prey, B))
    heuristic = HeuristicPrey(B, n_predators, n_prey, S, chunk_elements=4096)  # several chunks
    heuristic.forces(delta, dist, uniforms, out)
    for b in range(B):
        for q in range(n_prey):
            u = uniforms[b, q * S : (q + 1) * S]
            v = uniforms[b, n_prey * S + q * S : n_prey * S + (q + 1) * S]
            offsets, score, to_predators = _brute_force(prey_pos[b, q], pred_pos[b], u, v)
            force = out[:, q, b]
            clearly_valid = to_predators.min(axis=1) >= R_CATCH + 1e-6
            if not np.any(to_predators.min(axis=1) >= R_CATCH - 1e-6):
                np.testing.assert_array_equal(force, 0.0)
                continue
            # the force is one of the candidate offsets (float32 trigonometry: within 1e-6)
            k = int(np.argmin(np.linalg.norm(offsets - force, axis=1)))
            assert np.linalg.norm(offsets[k] - force) < 1e-6
            # ... a valid one, and the best valid one up to float32 rounding of the scores
            assert np.linalg.norm(prey_pos[b, q] + force - pred_pos[b], axis=1).min() >= R_CATCH - 1e-12
            if clearly_valid.any():
                assert score[k] >= score[clearly_valid].max() - 1e-5


# --------------------------------------------------------------------------- unscaled force (test 6)


def test_prey_free_running_speed_stays_below_0_4(make_env, scene):
    # the only predator near the prey is 3 units away: no contact, the prey runs freely. With the
    # unscaled force |u| <= 1 its speed obeys v' = 0.75 v + 0.1 u <= 0.4; scaled by 4.0 it would hit 1.3
    env = make_env(scenario="3a", num_envs=64)
    rng = np.random.default_rng(3)
    prey = rng.uniform(-1, 1, (64, 1, 2))
    layout = {"prey": prey, "predators": np.concatenate([prey + [3.0, 0.0], prey + [200.0, 0.0], prey + [300.0, 0.0]], axis=1),
              "landmarks": np.array([[-100.0, 100.0], [-100.0, 110.0]])}  # fmt: skip
    env.reset(seed=5, options={"layout": layout})
    top = 0.0
    for _ in range(24):
        env.step(_rest(env))
        speed = np.linalg.norm(env.velocities[:, 3], axis=-1)
        assert np.all(speed <= 0.4 + 1e-9)
        top = max(top, float(speed.max()))
    assert top > 0.3  # it does run (close to its terminal speed 0.4 |u|)
