"""Slow learning checks for the policy-based algorithms (``pytest -m slow``).

Every check measures a uniformly random policy on the same evaluation env and seed inside the
test, then requires the trained greedy (deterministic) policy to beat it clearly.

1. Matrix game (shaped, `<algo>_matrix` presets, 10,000 env steps per run, seeds 0-2, 2 to 18 s
   per run on one thread, DOP the slowest): RIIT, VMIX, LICA and DOP find the optimum (0, 0) in at
   least 2 of 3 seeds (a random policy picks it with probability 1/9). Measured: 3/3 for each.
2. Small Discrete PP (the task of ``test_baselines_slow_learning.py``: 5x5 world, 2 predators,
   1 stag that needs both predators, capture terminal and worth 10, 50-step limit; a random policy
   rarely captures: 0 in 200 episodes in one measurement, 1 in the test's 32, return 0.31).
   Greedy test return over 32 episodes, seed 0, no agent id; budgets, and greedy returns measured
   at those budgets in separate runs (16 episodes, one torch thread, CPU time of the training):

   | algorithm | settings | budget | measured | CPU time |
   |---|---|---|---|---|
   | RIIT | preset, off-policy buffer 1000 | 100k steps | 6.9 | ~40 s |
   | VMIX | preset, ε annealed over 20k steps | 150k steps | 8.75 | ~20 s |
   | LICA | preset (adaptive entropy 0.06) | 300k steps | 10.0 (3.12 at 150k, 6.25 at 200k) | ~120 s |
   | DOP | preset (ε 0.5 -> 0.05 over 500k) | up to 300k steps, seeds 0-2 (below) | 5.62 (2.5 at 100k, 3.75 at 125k) | ~350 s |

   Each check requires the return to exceed the random policy's by 2.5 (8 more captures in 32
   episodes). In the suite (2 shared cores) the checks measured RIIT 8.75, VMIX 9.06, LICA 10.0 and
   DOP 5.31 against the random 0.31.

   DOP's greedy return depends on the seed and on floating-point rounding: ordering a replay
   batch's episodes longest first (the same episodes; per-step losses equal to 2e-7) moved seed 0
   at 200k steps from 6.25 to 1.25. Over seeds 0-4 at 200k it measured 6.25, 5.0, 0.94, 1.25,
   3.12 with the batch in slot order and 1.25, 4.69, 4.06, 7.5, 8.12 longest first (the current
   order), and single runs learn unevenly (seed 0: 2.19 at 100k, 3.12 at 150k, 1.25 at 200k, 3.12
   at 250k, 4.06 at 300k). So DOP's check evaluates every 50k steps up to 300k and requires 2 of
   seeds 0-2 to beat random by 2.5 at an evaluation; in the suite seed 0 did at 100k (3.75), seed
   1 at 150k (3.44) and seed 2 at 200k (4.06).
3. Continuous PP 3a with continuous actions (RIIT's FACMAC-style deterministic actor, preset
   ``riit_cpp`` with ``buffer_size`` 64 and 2 training calls per iteration), 100,000 env steps,
   seed 0, greedy test return over 40 episodes against uniform random actions in [-1, 1] on the
   same env and seed (0.75 in the test; 0.25 with another draw). The check requires the random
   return + 5; in the suite it measured 65.25 (228 s). Separate runs with these settings: seed 0
   reached 4.25 after 40k steps and 38.0 after 80k; seed 1 5.75 after 60k, 7.5 after 80k and
   92.25 after 100k (about 220 s of CPU per 100k steps).
"""

from __future__ import annotations

import numpy as np
import pytest
import torch

import depp_envs
from baselines.algos import DOP, LICA, RIIT, VMIX
from baselines.common.evaluation import evaluate
from baselines.experiments.matrix_games import train_one

ENV_KW = dict(world_shape=[5, 5], n_agents=2, n_stags=1, n_hare=0, episode_limit=50, capture_terminal=True)
CPP = "depp/ContinuousPP-3a-v0"


def _env(n):
    return depp_envs.make_batched("depp/DiscretePP-v0", n, **ENV_KW)


def random_policy_return(env, n_episodes: int, seed: int) -> float:
    """Mean return of uniformly random actions (among the available ones; uniform in the Box if continuous)."""
    rng = np.random.default_rng(seed)
    step = env.reset(seed=seed)
    returns: list[float] = []
    while len(returns) < n_episodes:
        if env.discrete:
            scores = rng.random(step.avail_actions.shape)
            scores[~step.avail_actions] = -1.0
            actions = scores.argmax(-1)
        else:
            box = env.action_space
            actions = rng.uniform(box.low, box.high, (env.num_envs, env.n_agents, *box.shape)).astype(np.float32)
        step = env.step(actions)
        done = step.terminated | step.truncated
        returns += step.info["episode_return"][done].tolist()
    return float(np.mean(returns[:n_episodes]))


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
        (RIIT, dict(off_buffer_size=1000, monotonic=False), 100_000),
        (VMIX, dict(exploration_steps=20_000), 150_000),
        (VMIX, dict(exploration_steps=20_000, monotonic=False), 150_000),
        (LICA, dict(), 300_000),
    ],
    ids=["riit", "riit-nonmonotonic", "vmix", "vmix-nonmonotonic", "lica"],
)
def test_policy_based_improve_on_small_discrete_pp(cls, kwargs, steps):
    torch.set_num_threads(1)
    random_return = random_policy_return(_env(4), 32, seed=1)
    model = cls(env=_env(8), obs_agent_id=False, seed=0, **kwargs)
    model.learn(steps)
    result = evaluate(model, _env(4), n_eval_episodes=32, seed=1)
    print(f"{cls.__name__} small Discrete PP after {model.num_timesteps} steps: {result['mean_return']} (random {random_return})")
    assert result["mean_return"] > random_return + 2.5, (random_return, result)


@pytest.mark.slow
def test_dop_improves_on_small_discrete_pp_in_2_of_3_seeds():
    """DOP's greedy return on the small task rises unevenly and moves with floating-point rounding
    (see the module docstring), so the check is whether it beats random by 2.5 at one of its
    evaluations every 50k steps up to 300k, in at least 2 of seeds 0-2."""
    torch.set_num_threads(1)
    random_return = random_policy_return(_env(4), 32, seed=1)
    reached = {}
    for seed in range(3):
        model = DOP(env=_env(8), obs_agent_id=False, seed=seed)
        curve = []
        while model.num_timesteps < 300_000 and not (curve and curve[-1] > random_return + 2.5):
            model.learn(50_000, reset_num_timesteps=False)
            curve.append(evaluate(model, _env(4), n_eval_episodes=32, seed=1)["mean_return"])
        reached[seed] = curve
        print(f"DOP seed {seed} small Discrete PP, every 50k steps: {curve} (random {random_return})")
    assert sum(curve[-1] > random_return + 2.5 for curve in reached.values()) >= 2, (random_return, reached)


@pytest.mark.slow
def test_riit_continuous_actions_improve_on_continuous_pp_3a():
    torch.set_num_threads(1)
    eval_env = depp_envs.make_batched(CPP, 8)
    random_return = random_policy_return(eval_env, 40, seed=1)
    model = RIIT.from_preset("riit_cpp", env=depp_envs.make_batched(CPP, 4), seed=0, buffer_size=64, updates_per_iteration=2)
    model.learn(100_000)
    result = evaluate(model, eval_env, n_eval_episodes=40, seed=1)
    print(f"RIIT continuous PP 3a after {model.num_timesteps} steps: {result['mean_return']} (random {random_return})")
    assert result["mean_return"] > random_return + 5.0, (random_return, result)
    # the greedy actions stay inside the Box (the env refuses anything else by default)
    actions, _ = model.predict(np.random.default_rng(0).normal(size=(16, 3, model.obs_dim)).astype(np.float32), deterministic=True)
    assert np.all(np.abs(actions) <= 1.0)
