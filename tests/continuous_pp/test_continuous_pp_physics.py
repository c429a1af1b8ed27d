"""Physics of Continuous Predator-Prey against hand-computed values (docs/reference/continuous_pp.md §1-§2, §4, §7; tests 2-4, 10).

Every expected number here is worked out by hand from the spec's constants (dt 0.1, damping 0.25,
accel 3.0, contact force 100, margin 0.001, sizes 0.075 / 0.05 / 0.2, max speed 1.0 / 1.3), not
produced by the code under test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from depp_envs.continuous_pp import physics

# --------------------------------------------------------------------------- constants


def test_constants_match_the_spec():
    assert physics.DT == 0.1
    assert physics.DAMPING == 0.25
    assert physics.CONTACT_FORCE == 100.0
    assert physics.CONTACT_MARGIN == 0.001
    assert physics.MASS == 1.0
    assert (physics.PREDATOR_SIZE, physics.PREY_SIZE, physics.LANDMARK_SIZE) == (0.075, 0.05, 0.2)
    assert (physics.PREDATOR_MAX_SPEED, physics.PREY_MAX_SPEED) == (1.0, 1.3)
    assert (physics.PREDATOR_ACCEL, physics.PREY_ACCEL) == (3.0, 4.0)
    assert abs(physics.CATCH_DISTANCE - 0.125) < 1e-15


def _full_x(env, first=1.0):
    """Continuous action [B, N, 2]: predator 0 pushes (first, 0), the others rest."""
    action = np.zeros((env.num_envs, env.n_predators, 2), dtype=np.float32)
    action[:, 0, 0] = first
    return action


# --------------------------------------------------------------------------- integration (test 2)


def test_speed_sequence_under_constant_full_force(make_env, scene):
    env = make_env(scenario="3a")
    scene(env, predators={0: (0.0, 0.0)})
    # v_t = 0.75 v_{t-1} + 0.3, capped at 1.0 (the uncapped fixed point is 0.3 / 0.25 = 1.2)
    expected = [0.3, 0.525, 0.69375, 0.8203125, 0.915234375, 0.98642578125, 1.0, 1.0, 1.0, 1.0]
    x = 0.0
    for t, speed in enumerate(expected):
        env.step(_full_x(env))
        x += 0.1 * speed  # position moves with the new velocity
        vx, vy = env.velocities[0, 0]
        assert vx == pytest.approx(speed, abs=1e-12), f"step {t + 1}"
        assert vy == 0.0
        assert env.positions[0, 0, 0] == pytest.approx(x, abs=1e-12)
        assert env.positions[0, 0, 1] == 0.0
    # once capped, one step moves exactly max_speed * dt = 0.1
    before = env.positions[0, 0, 0]
    env.step(_full_x(env))
    assert env.positions[0, 0, 0] - before == pytest.approx(0.1, abs=1e-12)


def test_first_step_from_rest_moves_0_03(make_env, scene):
    env = make_env(scenario="3a")
    scene(env, predators={0: (0.25, -0.5)})
    env.step(_full_x(env))
    assert env.positions[0, 0] == pytest.approx([0.28, -0.5], abs=1e-12)


def test_damping_and_semi_implicit_order_on_two_steps(make_env, scene):
    env = make_env(scenario="3a")
    velocities = np.array([[0.5, 0.0]] + [[0.0, 0.0]] * 2)
    scene(env, predators={0: (0.0, 0.0)}, predator_velocities=velocities)
    # step 1: v = 0.5 * 0.75 + 3 * 1 * 0.1 = 0.675, p = 0 + 0.0675 (new velocity; the explicit
    # order would move by the old 0.05)
    env.step(_full_x(env, 1.0))
    assert env.velocities[0, 0] == pytest.approx([0.675, 0.0], abs=1e-12)
    assert env.positions[0, 0] == pytest.approx([0.0675, 0.0], abs=1e-12)
    # step 2 with action (-1, 0.5): v = (0.675 * 0.75 - 0.3, 0 + 0.15) = (0.20625, 0.15)
    action = np.zeros((1, 3, 2), dtype=np.float32)
    action[0, 0] = (-1.0, 0.5)
    env.step(action)
    assert env.velocities[0, 0] == pytest.approx([0.20625, 0.15], abs=1e-12)
    assert env.positions[0, 0] == pytest.approx([0.088125, 0.015], abs=1e-12)


def test_speed_cap_scales_the_velocity_vector(make_env, scene):
    env = make_env(scenario="3a")
    velocities = np.array([[0.9, 0.9], [0.0, 0.0], [0.0, 0.0]])
    scene(env, predators={0: (0.0, 0.0)}, predator_velocities=velocities)
    action = np.zeros((1, 3, 2), dtype=np.float32)
    action[0, 0] = (1.0, 1.0)
    env.step(action)
    # (0.9, 0.9) * 0.75 + (0.3, 0.3) = (0.975, 0.975), |v| = 1.3789 > 1 -> (1, 1) / sqrt(2)
    s = 1.0 / math.sqrt(2.0)
    assert env.velocities[0, 0] == pytest.approx([s, s], abs=1e-12)
    assert env.positions[0, 0] == pytest.approx([0.1 * s, 0.1 * s], abs=1e-12)


def test_prey_cap_is_1_3(make_env, scene):
    env = make_env(scenario="3a")
    scene(env, prey={0: (0.0, 0.0)}, prey_velocities=np.array([[5.0, 0.0]]))
    env.step(np.zeros((1, 3, 2), dtype=np.float32))
    # 5 * 0.75 = 3.75, plus a prey force of norm <= 1 (<= 0.1 of velocity): far above the cap
    assert np.linalg.norm(env.velocities[0, 3]) == pytest.approx(1.3, abs=1e-12)


# --------------------------------------------------------------------------- clipping (test 3)


def test_out_of_range_action_is_refused_by_default(make_env):
    env = make_env(scenario="3a")
    env.reset(seed=0)
    action = np.zeros((1, 3, 2), dtype=np.float32)
    action[0, 1] = (5.0, -7.0)
    with pytest.raises(ValueError, match="clip_actions=True"):
        env.step(action)


def test_clipped_action_behaves_exactly_like_the_bound(make_env):
    big = make_env(scenario="3a", clip_actions=True)
    unit = make_env(scenario="3a", clip_actions=True)
    big.reset(seed=3)
    unit.reset(seed=3)
    a_big = np.zeros((1, 3, 2), dtype=np.float32)
    a_unit = np.zeros((1, 3, 2), dtype=np.float32)
    a_big[0, 0] = (5.0, -7.0)
    a_unit[0, 0] = (1.0, -1.0)
    for _ in range(5):
        s_big, s_unit = big.step(a_big), unit.step(a_unit)
        np.testing.assert_array_equal(big.positions, unit.positions)
        np.testing.assert_array_equal(s_big.obs, s_unit.obs)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_actions_raise(make_env, bad):
    env = make_env(scenario="3a", clip_actions=True)
    env.reset(seed=0)
    action = np.zeros((1, 3, 2), dtype=np.float32)
    action[0, 2, 1] = bad
    with pytest.raises(ValueError, match="finite"):
        env.step(action)


# --------------------------------------------------------------------------- contact forces (test 4)


def _contact_scene(env, scene, gap):
    """Predators 0 and 1 on the x axis at centre distance 0.15 + gap, at rest, no actions."""
    scene(env, predators={0: (0.0, 0.0), 1: (0.15 + gap, 0.0)})
    env.step(np.zeros((1, 3, 2), dtype=np.float32))


@pytest.mark.parametrize("gap", [-0.01, -0.05, 0.01, 0.03])
def test_contact_force_matches_the_formula(make_env, scene, gap):
    env = make_env(scenario="3a")
    _contact_scene(env, scene, gap)
    # direct evaluation of docs/reference/continuous_pp.md §2.3: pen = k log(1 + exp(-gap / k)), f = 100 pen along the axis
    k = 0.001
    pen = k * math.log1p(math.exp(-gap / k))
    force = 100.0 * pen
    dv = force * 0.1  # from rest: v = F dt (mass 1)
    # predator 0 is pushed to -x, predator 1 to +x; both move by v * dt
    assert env.velocities[0, 0] == pytest.approx([-dv, 0.0], rel=1e-9, abs=1e-300)
    assert env.velocities[0, 1] == pytest.approx([dv, 0.0], rel=1e-9, abs=1e-300)
    assert env.positions[0, 0, 0] == pytest.approx(-0.1 * dv, rel=1e-9, abs=1e-18)
    assert env.positions[0, 1, 0] == pytest.approx(0.15 + gap + 0.1 * dv, rel=1e-12)


def test_contact_force_worked_example():
    """Overlap 0.01: z = 10, softplus(10) = 10.0000453989..., so f = 1.00000453989 (docs/reference/continuous_pp.md §2.3)."""
    pen = physics.softplus_penetration(np.array([-0.01, 0.01]))
    assert pen[0] == pytest.approx(0.0100000453989, rel=1e-10)
    # "at d - d_min = 0.01 the penetration term is about 4.5e-8"
    assert pen[1] == pytest.approx(4.5398899e-8, rel=1e-7)


def test_no_cut_off_tiny_force_at_small_gap(make_env, scene):
    env = make_env(scenario="3a")
    _contact_scene(env, scene, 0.2)
    # pen = 0.001 exp(-200) = 1.383e-90: tiny, but not zero
    expected_v = 0.1 * 100.0 * 0.001 * math.exp(-200.0)
    assert env.velocities[0, 1, 0] == pytest.approx(expected_v, rel=1e-9)
    assert env.velocities[0, 1, 0] > 0.0


def test_zero_distance_gives_zero_force_not_nan(make_env, scene):
    env = make_env(scenario="3a")
    scene(env, predators={0: (0.3, 0.3), 1: (0.3, 0.3)})
    env.step(np.zeros((1, 3, 2), dtype=np.float32))
    assert np.all(np.isfinite(env.positions))
    np.testing.assert_array_equal(env.positions[0, :2], [[0.3, 0.3], [0.3, 0.3]])
    np.testing.assert_array_equal(env.velocities[0, :2], 0.0)


def test_landmarks_never_move_and_push_movables(make_env, scene):
    env = make_env(scenario="3a")
    # predator 0 at centre distance 0.2 from landmark 0 (d_min 0.275): overlap 0.075, z = 75,
    # pen = 0.075 (+ log1p(e^-75) ~ 3e-33), f = 7.5 -> v = 0.75, p = 0.2 + 0.075
    scene(env, predators={0: (0.2, 0.0)}, landmarks={0: (0.0, 0.0)})
    landmarks_before = env.positions[0, 4:].copy()
    env.step(np.zeros((1, 3, 2), dtype=np.float32))
    np.testing.assert_array_equal(env.positions[0, 4:], landmarks_before)
    np.testing.assert_array_equal(env.velocities[0, 4:], 0.0)
    assert env.velocities[0, 0] == pytest.approx([0.75, 0.0], abs=1e-12)
    assert env.positions[0, 0] == pytest.approx([0.275, 0.0], abs=1e-12)


def test_landmarks_never_move_under_random_play(make_env):
    env = make_env(scenario="9a", num_envs=32, clip_actions=True)
    env.reset(seed=5)
    start = env.positions[:, 18 - 6 :].copy()
    rng = np.random.default_rng(0)
    for _ in range(20):  # < 25: no auto-reset in between
        env.step(rng.uniform(-1, 1, (32, 9, 2)).astype(np.float32))
        np.testing.assert_array_equal(env.positions[:, 12:], start)
        np.testing.assert_array_equal(env.velocities[:, 12:], 0.0)


def test_positions_and_velocities_are_read_only_views(make_env):
    env = make_env(scenario="6a", num_envs=3)
    env.reset(seed=0)
    assert env.positions.shape == (3, 12, 2) and env.velocities.shape == (3, 12, 2)
    assert env.prey_forces.shape == (3, 2, 2)
    for view in (env.positions, env.velocities, env.prey_forces):
        with pytest.raises(ValueError):
            view[0, 0, 0] = 1.0


# --------------------------------------------------------------------------- discrete mode (test 10)


@pytest.mark.parametrize("action, direction", [(0, (0, 0)), (1, (-1, 0)), (2, (1, 0)), (3, (0, -1)), (4, (0, 1))])
def test_discrete_action_is_three_times_a_unit_force(make_env, scene, action, direction):
    env = make_env(scenario="3a", action_mode="discrete")
    scene(env, predators={0: (0.0, 0.0)})
    actions = np.zeros((1, 3), dtype=np.int64)
    actions[0, 0] = action
    env.step(actions)
    # from rest: v = 3 e(a) * 0.1 = 0.3 e(a), p = 0.03 e(a)
    assert env.velocities[0, 0] == pytest.approx(0.3 * np.array(direction), abs=1e-12)
    assert env.positions[0, 0] == pytest.approx(0.03 * np.array(direction), abs=1e-12)


def test_discrete_mode_every_action_available(make_env):
    env = make_env(scenario="6a", action_mode="discrete", num_envs=2)
    step = env.reset(seed=0)
    assert step.avail_actions.shape == (2, 6, 5) and step.avail_actions.all()
    step = env.step(np.full((2, 6), 4, dtype=np.int64))
    assert step.avail_actions.all()
    with pytest.raises(ValueError):
        env.step(np.full((2, 6), 5, dtype=np.int64))
