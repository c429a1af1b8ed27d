"""The batched contract itself, on the tiny ToyTask: auto-reset, final_* entries, seeding,
validation of actions and the invalid_action modes."""

from __future__ import annotations

import numpy as np
import pytest
from toy_task import ToyTask

from depp_envs.core.batched import resolve_episode_limit
from depp_envs.core.random import CopyStreams


def test_reset_shapes_and_dtypes():
    env = ToyTask(num_envs=3)
    step = env.reset(seed=0)
    assert step.obs.shape == (3, 2, 3) and step.obs.dtype == np.float32
    assert step.state.shape == (3, 2) and step.state.dtype == np.float32
    assert step.avail_actions.shape == (3, 2, 3) and step.avail_actions.dtype == bool
    assert step.reward.shape == (3,) and np.all(step.reward == 0)
    assert step.terminated.dtype == bool and not step.terminated.any() and not step.truncated.any()
    assert step.agent_alive.shape == (3, 2) and step.agent_alive.all()


def test_truncation_at_limit_and_termination_wins():
    env = ToyTask(num_envs=64, episode_limit=3, p_end=0.3)
    env.reset(seed=1)
    actions = np.zeros((64, 2), dtype=np.int64)
    for t in range(1, 4):
        step = env.step(actions)
        draw_before = step.info["draw"]
        np.testing.assert_array_equal(step.terminated, draw_before < 0.3)
        if t < 3:
            assert not step.truncated.any()
        else:  # the limit: every copy not terminated now is truncated, never both
            np.testing.assert_array_equal(step.truncated, ~step.terminated)
        assert not (step.terminated & step.truncated).any()
        if step.terminated.any() or step.truncated.any():
            break


def test_same_step_autoreset_and_final_entries():
    env = ToyTask(num_envs=32, episode_limit=4, p_end=0.25)
    env.reset(seed=3)
    actions = np.ones((32, 2), dtype=np.int64)
    ended_total = 0
    for _ in range(20):
        u_before = env.u.copy()
        step = env.step(actions)
        done = step.terminated | step.truncated
        assert step.info["episode_length"].shape == (32,)
        if done.any():
            ended_total += int(done.sum())
            # final_obs holds the observation each ended copy reached before its reset
            final = step.info["final_obs"]
            np.testing.assert_allclose(final[done, :, 1], np.repeat(u_before[done, None], 2, axis=1).astype(np.float32))
            assert np.all(final[done, 0, 0] >= 1)  # at least one step was taken
            np.testing.assert_array_equal(step.info["final_state"][done, 0], final[done, 0, 0])
            # the returned obs of an ended copy is the fresh episode: step counter 0, new start value
            assert np.all(step.obs[done, :, 0] == 0.0)
            np.testing.assert_allclose(step.obs[done, 0, 1], env.u[done].astype(np.float32))
            # rows of copies that did not end equal the current observation
            np.testing.assert_array_equal(final[~done], step.obs[~done])
            assert step.info["final_avail_actions"].shape == (32, 2, 3)
        else:
            assert "final_obs" not in step.info
        # a continuing copy's counter is the number of steps since its last reset
        np.testing.assert_array_equal(env.step_count, step.obs[:, 0, 0].astype(np.int64))
    assert ended_total > 0


def test_episode_return_reported_when_episode_ends():
    env = ToyTask(num_envs=1, episode_limit=3, p_end=-1.0)  # never terminates: truncation at 3
    env.reset(seed=0)
    u = env.u[0]
    for _ in range(3):
        step = env.step(np.array([[2, 1]]))
    assert step.truncated[0] and not step.terminated[0]
    assert step.info["episode_length"][0] == 3
    assert step.info["episode_return"][0] == pytest.approx(3 * (3 + u))


def test_same_seed_identical_and_different_seeds_differ():
    def run(seed):
        env = ToyTask(num_envs=8, episode_limit=6, p_end=0.2)
        out = [env.reset(seed=seed).obs]
        for _ in range(15):
            step = env.step(np.zeros((8, 2), dtype=np.int64))
            out += [step.obs, step.reward, step.terminated]
        return out

    a, b, c = run(7), run(7), run(8)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)
    assert any(not np.array_equal(x, y) for x, y in zip(a, c))


def test_copies_are_seeded_seed_plus_j_independent_of_batch_size():
    big = ToyTask(num_envs=4, episode_limit=6, p_end=0.3)
    big_steps = [big.reset(seed=10).obs]
    for _ in range(12):
        big_steps.append(big.step(np.zeros((4, 2), dtype=np.int64)).obs)
    for j in range(4):
        single = ToyTask(num_envs=1, episode_limit=6, p_end=0.3)
        obs = [single.reset(seed=10 + j).obs]
        for _ in range(12):
            obs.append(single.step(np.zeros((1, 2), dtype=np.int64)).obs)
        for x, y in zip(big_steps, obs):
            np.testing.assert_array_equal(x[j], y[0])


def test_reset_without_seed_continues_the_stream():
    env = ToyTask(num_envs=2)
    first = env.reset(seed=5).obs.copy()
    second = env.reset().obs
    assert not np.array_equal(first[:, 0, 1], second[:, 0, 1])
    again = ToyTask(num_envs=2)
    np.testing.assert_array_equal(again.reset(seed=5).obs, first)


@pytest.mark.parametrize(
    ("actions", "message"),
    [
        (np.zeros((2, 3), dtype=np.int64), "shape"),
        (np.zeros((3, 2), dtype=np.int64), "shape"),
        (np.zeros((2, 2), dtype=np.float32), "integers"),
        (np.array([[0, 3], [0, 0]]), "out of range"),
        (np.array([[0, 0], [-1, 0]]), "out of range"),
        (np.array([[0, 2], [0, 0]]), "unavailable"),
    ],
)
def test_bad_actions_raise_value_error_naming_the_problem(actions, message):
    env = ToyTask(num_envs=2)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=message) as info:
        env.step(actions)
    assert "toy_task" in str(info.value)


def test_unavailable_action_error_names_agent_action_and_mask():
    env = ToyTask(num_envs=1)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action 2 of agent 'agent_1' \(copy 0\) is unavailable.*\[1, 1, 0\]"):
        env.step(np.array([[0, 2]]))


def test_noop_mode_executes_fallback_and_counts():
    env = ToyTask(num_envs=3, invalid_action="noop", p_end=-1.0)
    env.reset(seed=0)
    step = env.step(np.array([[2, 2], [1, 1], [0, 2]]))
    np.testing.assert_array_equal(step.info["invalid_actions"], [1, 0, 1])
    np.testing.assert_array_equal(env.executed, [[2, 0], [1, 1], [0, 0]])
    np.testing.assert_allclose(step.reward, env.u + [2, 2, 0])


def test_constructor_validation():
    with pytest.raises(ValueError, match="num_envs"):
        ToyTask(num_envs=0)
    with pytest.raises(ValueError, match="invalid_action"):
        ToyTask(invalid_action="ignore")
    with pytest.raises(ValueError, match="render_mode"):
        ToyTask(render_mode="ansi")


def test_step_before_reset_and_after_end_without_autoreset():
    env = ToyTask(num_envs=1, episode_limit=1, autoreset=False)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros((1, 2), dtype=np.int64))
    env.reset(seed=0)
    step = env.step(np.zeros((1, 2), dtype=np.int64))
    assert step.truncated[0] or step.terminated[0]
    assert "final_obs" not in step.info
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros((1, 2), dtype=np.int64))


def test_copy_outputs_false_returns_internal_buffers():
    env = ToyTask(num_envs=2, copy_outputs=False)
    a = env.reset(seed=0).obs
    b = env.step(np.zeros((2, 2), dtype=np.int64)).obs
    assert a is b
    env2 = ToyTask(num_envs=2)
    c = env2.reset(seed=0).obs
    d = env2.step(np.zeros((2, 2), dtype=np.int64)).obs
    assert c is not d and not np.shares_memory(c, d)


def test_resolve_episode_limit():
    assert resolve_episode_limit(None, None, 200) == 200
    assert resolve_episode_limit(None, 7, 200) == 7
    assert resolve_episode_limit(9, 9, 200) == 9
    with pytest.raises(ValueError, match="disagree"):
        resolve_episode_limit(5, 6, 200)
    with pytest.raises(ValueError, match="episode_limit must be an int >= 1, got 0"):
        resolve_episode_limit(0, None, 200)
    with pytest.raises(ValueError, match="^battle: episode_limit must be an int >= 1, got 2.5"):
        resolve_episode_limit(None, 2.5, 200, where="battle")


@pytest.mark.parametrize("n_copies", [3, 300])  # 300: refills shared by threads
def test_copy_streams_read_each_generator_in_order_across_refills(n_copies):
    seeds = [11 + j for j in range(n_copies)]
    streams = CopyStreams(n_copies, block=64)
    streams.seed(seeds)
    drawn = np.concatenate([streams.uniform(7).copy() for _ in range(30)], axis=1)  # 210 numbers: 3 refills
    for j, seed in enumerate(seeds):
        np.testing.assert_array_equal(drawn[j], np.random.default_rng(seed).random(210))


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_copy_streams_do_not_depend_on_the_block_size(dtype):
    pattern = [5, 64, 1, 33, 17, 64, 2, 9] * 6
    sequences = []
    for block in (64, 100, 4096):
        streams = CopyStreams(2, block=block, dtype=dtype)
        streams.seed([4, 5])
        sequences.append(np.concatenate([streams.uniform(k).copy() for k in pattern], axis=1))
        assert sequences[-1].dtype == dtype
    np.testing.assert_array_equal(sequences[0], sequences[1])
    np.testing.assert_array_equal(sequences[0], sequences[2])
    np.testing.assert_array_equal(sequences[0][1], np.random.default_rng(5).random(sum(pattern), dtype=dtype))


def test_copy_streams_partial_draws_keep_each_copy_independent():
    a = CopyStreams(2, block=64)
    a.seed([1, 2])
    a.uniform_for(np.array([0]), 7)
    later = a.uniform(3)
    b = CopyStreams(1, block=64)
    b.seed([2])
    np.testing.assert_array_equal(later[1], b.uniform(3)[0])  # copy 1 untouched by copy 0's draws


def test_copy_streams_realign_after_partial_draws_and_read_in_order():
    # aligned slices, a draw for one copy (unaligned), the same draw for the other copy (aligned again),
    # then aligned slices across a refill: every copy still reads its own generator's numbers in order
    streams = CopyStreams(2, block=64)
    streams.seed([21, 22])
    drawn: list[list[np.ndarray]] = [[], []]
    for _ in range(3):
        both = streams.uniform(10).copy()
        drawn[0].append(both[0])
        drawn[1].append(both[1])
        drawn[0].append(streams.uniform_for(np.array([0]), 5)[0].copy())
        drawn[1].append(streams.uniform_for(np.array([1]), 5)[0].copy())
        both = streams.uniform(20).copy()  # crosses a refill on the third round
        drawn[0].append(both[0])
        drawn[1].append(both[1])
    for j, seed in enumerate([21, 22]):
        sequence = np.concatenate(drawn[j])
        np.testing.assert_array_equal(sequence, np.random.default_rng(seed).random(sequence.size))
