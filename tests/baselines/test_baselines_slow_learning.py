"""Slow learning checks (``pytest -m slow``): VDN and QMIX on a small Discrete Predator-Prey task.

Task: ``depp/DiscretePP-v0`` shrunk to a 5x5 world with 2 predators and 1 stag (capture needs
both predators; capture is terminal and worth 10; 50-step limit). Budget: 100,000 env steps per run, 8 episodes
per iteration, batch 32 / buffer 1000, ε annealed over 20,000 steps. A random policy's greedy
test return is about 0; the checks require the greedy test return to clearly exceed it.
"""

from __future__ import annotations

import pytest
import torch

import depp_envs
from baselines.algos import QMIX, VDN
from baselines.common.evaluation import evaluate

ENV_KW = dict(world_shape=[5, 5], n_agents=2, n_stags=1, n_hare=0, episode_limit=50, capture_terminal=True)


def _env(n):
    return depp_envs.make_batched("depp/DiscretePP-v0", n, **ENV_KW)


@pytest.mark.slow
@pytest.mark.parametrize("cls", [VDN, QMIX])
def test_value_decomposition_solves_small_discrete_pp(cls):
    torch.set_num_threads(1)
    model = cls(env=_env(8), batch_size=32, buffer_size=1000, exploration_steps=20_000, obs_agent_id=False, seed=0)
    random_return = evaluate(model, _env(4), n_eval_episodes=16, seed=1)["mean_return"]
    model.learn(100_000)
    result = evaluate(model, _env(4), n_eval_episodes=16, seed=1)
    assert result["mean_return"] > random_return + 5.0, (random_return, result)
