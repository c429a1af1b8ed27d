"""Discrete PP randomness: seeding, batch-size independence, threads, and an independent reference model."""

from __future__ import annotations

import numpy as np
import pytest
from dpp_scenes import RecordedDraws, ReferenceModel, make

from depp_envs import discrete_pp_v0
from depp_envs.predator_prey import compiled


def random_actions(rng: np.random.Generator, avail: np.ndarray, catch_bias: float = 0.0) -> np.ndarray:
    """Uniform over available actions, optionally preferring catch where it is available."""
    priorities = rng.random(avail.shape) * avail
    if catch_bias and avail.shape[-1] == 6:
        priorities[..., 5] += catch_bias * avail[..., 5]
    return priorities.argmax(axis=-1)


def rollout(env, seed: int, steps: int, policy_seed: int = 0):
    """Random play: every step's arrays."""
    step = env.reset(seed=seed)
    rng = np.random.default_rng(policy_seed)
    out = [(step.obs.copy(), step.state.copy(), step.avail_actions.copy())]
    for _ in range(steps):
        step = env.step(random_actions(rng, step.avail_actions, catch_bias=0.5))
        out.append(
            (
                step.obs.copy(),
                step.state.copy(),
                step.avail_actions.copy(),
                step.reward.copy(),
                step.terminated.copy(),
                step.truncated.copy(),
            )
        )
    return out


def assert_same(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        for p, q in zip(x, y):
            np.testing.assert_array_equal(p, q)


def test_same_seed_same_episodes():
    assert_same(rollout(make(num_envs=3), 5, 450), rollout(make(num_envs=3), 5, 450))


def test_different_seeds_different_layouts():
    layouts = {tuple(make().reset(seed=s).state[0].tolist()) for s in range(20)}
    assert len(layouts) == 20


def test_reset_without_seed_continues_the_stream():
    env = make()
    first = env.reset(seed=0).state.copy()
    second = env.reset().state.copy()
    assert not np.array_equal(first, second)
    np.testing.assert_array_equal(make().reset(seed=0).state, first)


def test_parallel_env_same_seed_same_episode():
    def episode(seed):
        env = discrete_pp_v0.parallel_env()
        obs, infos = env.reset(seed=seed)
        rng = np.random.default_rng(1)
        trace = [obs["predator_0"].copy()]
        while env.agents:
            actions = {a: int(rng.choice(np.flatnonzero(infos[a]["action_mask"]))) for a in env.agents}
            obs, rewards, _, _, infos = env.step(actions)
            if obs:
                trace.append(obs["predator_0"].copy())
            trace.append(rewards["predator_0"])
        return trace

    a, b = episode(9), episode(9)
    assert len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b))


@pytest.mark.parametrize("num_envs", [4, 8])
def test_copy_j_equals_a_single_env_seeded_s_plus_j(num_envs):
    seed, steps = 40, 230  # past the first auto-reset (an episode lasts at most 200 steps)
    batch = make(num_envs=num_envs)
    step = batch.reset(seed=seed)
    rngs = [np.random.default_rng(100 + j) for j in range(num_envs)]
    singles = [make(num_envs=1) for _ in range(num_envs)]
    single_steps = [env.reset(seed=seed + j) for j, env in enumerate(singles)]
    single_rngs = [np.random.default_rng(100 + j) for j in range(num_envs)]
    for _ in range(steps):
        actions = np.stack([random_actions(rngs[j], step.avail_actions[j]) for j in range(num_envs)])
        step = batch.step(actions)
        for j, env in enumerate(singles):
            s = env.step(random_actions(single_rngs[j], single_steps[j].avail_actions[0])[None])
            single_steps[j] = s
            np.testing.assert_array_equal(step.obs[j], s.obs[0])
            np.testing.assert_array_equal(step.state[j], s.state[0])
            assert step.reward[j] == s.reward[0] and step.terminated[j] == s.terminated[0] and step.truncated[j] == s.truncated[0]


CONFIGS = [
    {},
    {"preset": "pred_prey_punish"},
    {"n_hare": 3, "n_stags": 4, "p_stags_rest": 0.3, "p_hare_rest": 0.5},
    {"remove_frozen": False},
    {"capture_action": False},
    {"n_agents": 10, "n_stags": 9, "world_shape": [7, 9]},  # orders by argsort (more than 8 entities)
    {"reward_collision": -1.0, "reward_time": -0.1, "capture_terminal": True},
    {"agent_obs": [0, 1], "capture_action_conditions": [3, 2]},
]


@pytest.mark.parametrize("config", [{}, CONFIGS[-1]], ids=["default", "last-config"])
def test_threaded_numba_kernel_equals_the_single_threaded_one(config, monkeypatch):
    """From THREADED_MIN_COPIES copies on the kernels split the copies over threads (numba's, or Python
    threads as in a forked child): the same trajectory as one thread, bit for bit."""
    from depp_envs.core import threads

    B = compiled.THREADED_MIN_COPIES + 13  # blocks of unequal size
    before = threads.get_num_threads()
    runs = []
    try:
        for n, forked in ((1, False), (3, False), (3, True)):
            threads.set_num_threads(n)
            monkeypatch.setattr(threads, "_forked_child", forked)
            assert threads.blocks_for(B, compiled.THREADED_MIN_COPIES) == n
            env = make(num_envs=B, invalid_action="noop", **config)
            trace = rollout(env, 3, 120)
            trace.append((env.predator_positions, env.prey_positions, env.prey_alive, env.frozen, env.grid))
            runs.append(trace)
    finally:
        threads.set_num_threads(before)
    assert_same(runs[0], runs[1])
    assert_same(runs[0], runs[2])
    assert threads.blocks_for(compiled.THREADED_MIN_COPIES - 1, compiled.THREADED_MIN_COPIES) == 1


def check_against_reference(config: dict, num_envs: int, steps: int, autoreset: bool = False) -> None:
    """Step the env and one ReferenceModel per copy side by side; compare everything after every step."""
    env = make(num_envs=num_envs, autoreset=autoreset, **config)
    draws = RecordedDraws(env)
    rng = np.random.default_rng(7)
    step = env.reset(seed=11)
    models = [ReferenceModel(env, j) for j in range(num_envs)]
    for _ in range(steps):
        for j, model in enumerate(models):
            assert step.avail_actions[j].astype(int).tolist() == [model.mask(i) for i in range(env.n_agents)]
            np.testing.assert_array_equal(step.state[j], model.state())
            for i in range(env.n_agents):
                np.testing.assert_array_equal(step.obs[j, i], model.obs(i))
        actions = random_actions(rng, step.avail_actions, catch_bias=0.5)
        step = env.step(actions)
        u = draws.log[-1]
        done = step.terminated | step.truncated
        for j, model in enumerate(models):
            reward, terminated = model.step(actions[j].tolist(), u[j].tolist())
            assert step.reward[j] == pytest.approx(reward, abs=1e-12)
            assert bool(step.terminated[j]) == terminated
            if done[j] and autoreset:
                models[j] = ReferenceModel(env, j)  # the copy was reset inside step(): follow its new episode
                continue
            assert env.predator_positions[j].tolist() == [list(p) for p in model.pred]
            assert env.frozen[j].tolist() == model.frozen
            assert env.prey_alive[j].tolist() == model.alive
            alive_cells = [list(q) for q, a in zip(model.prey, model.alive) if a]
            assert [list(q) for q, a in zip(env.prey_positions[j].tolist(), env.prey_alive[j]) if a] == alive_cells
        if done.any() and not autoreset:
            step = env.reset()
            models = [ReferenceModel(env, j) for j in range(num_envs)]


@pytest.mark.parametrize("config", CONFIGS, ids=[str(i) for i in range(len(CONFIGS))])
@pytest.mark.parametrize("num_envs", [1, 5])
def test_matches_the_reference_model(config, num_envs):
    check_against_reference(config, num_envs, steps=120 if num_envs == 1 else 60)


@pytest.mark.parametrize("config", [CONFIGS[0], CONFIGS[3]], ids=["default", "remove_frozen_false"])
def test_matches_the_reference_model_across_auto_resets(config):
    check_against_reference({**config, "episode_limit": 40}, 3, steps=130, autoreset=True)


@pytest.mark.slow
@pytest.mark.parametrize("config", CONFIGS, ids=[str(i) for i in range(len(CONFIGS))])
def test_matches_the_reference_model_long(config):
    check_against_reference(config, 7, steps=1000, autoreset=True)


def test_initial_placement_is_uniform_and_injective():
    copies = 4000
    env = make(num_envs=copies)
    env.reset(seed=2)
    pred = env.predator_positions
    prey = env.prey_positions
    cells = np.concatenate([pred, prey], axis=1)
    flat = cells[..., 0] * 10 + cells[..., 1]
    assert all(len(set(row)) == 16 for row in flat.tolist())  # one entity per cell
    for column in (0, 7, 8, 15):  # the first and last predator, the first and last stag
        counts = np.bincount(flat[:, column], minlength=100)
        expected = copies / 100
        chi2 = ((counts - expected) ** 2 / expected).sum()
        assert chi2 < 99 + 6 * np.sqrt(2 * 99), (column, chi2)  # df = 99
