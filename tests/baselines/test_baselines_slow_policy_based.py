"""Slow learning checks for the policy-based algorithms (``pytest -m slow``).

1. Matrix game (shaped, `<algo>_matrix` presets, 10,000 env steps per run, seeds 0-2, 2 to 18 s
   per run on one thread, DOP the slowest): RIIT, VMIX, LICA and DOP find the optimum (0, 0) in at least 2 of 3 seeds (a
   random policy picks it with probability 1/9). Measured: 3/3 for each.
2. Small Discrete PP (the task of ``test_baselines_slow_learning.py``: 5x5 world, 2 predators,
   1 stag, capture terminal and worth 10, 50-step limit): RIIT (its preset, off-policy buffer 1000,
   no agent id) for 100,000 env steps and VMIX (its preset, no agent id, ε annealed over 20,000
   steps) for 150,000 env steps. The untrained greedy test return is about 0; the checks require it
   to clearly improve (+3). Measured with seed 0 on 2 shared cores: RIIT reached 6.9 after 100k
   steps, VMIX 8.75 after 150k steps; the two checks took 44 s and 21 s (the whole file 107 s). LICA (its preset, no agent id) only
   reached 2.5 after 100k steps, so it has no Discrete PP check yet; DOP was not run on it.
"""

from __future__ import annotations

import pytest
import torch

import depp_envs
from baselines.algos import RIIT, VMIX
from baselines.common.evaluation import evaluate
from baselines.experiments.matrix_games import train_one

ENV_KW = dict(world_shape=[5, 5], n_agents=2, n_stags=1, n_hare=0, episode_limit=50, capture_terminal=True)


def _env(n):
    return depp_envs.make_batched("depp/DiscretePP-v0", n, **ENV_KW)


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["riit", "vmix", "lica", "dop"])
def test_policy_based_find_the_shaped_matrix_optimum(algo):
    results = [train_one(algo, "shaped", seed, steps=10_000) for seed in range(3)]
    assert sum(r.greedy == (0, 0) for r in results) >= 2, [r.greedy for r in results]


@pytest.mark.slow
@pytest.mark.parametrize(
    ("cls", "kwargs", "steps"),
    [
        (RIIT, dict(off_buffer_size=1000), 100_000),
        (VMIX, dict(exploration_steps=20_000), 150_000),
    ],
)
def test_policy_based_improve_on_small_discrete_pp(cls, kwargs, steps):
    torch.set_num_threads(1)
    model = cls(env=_env(8), obs_agent_id=False, seed=0, **kwargs)
    random_return = evaluate(model, _env(4), n_eval_episodes=16, seed=1)["mean_return"]
    model.learn(steps)
    result = evaluate(model, _env(4), n_eval_episodes=16, seed=1)
    assert result["mean_return"] > random_return + 3.0, (random_return, result)
