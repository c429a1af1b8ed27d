"""Determinism on a walled map over 2,000 steps with auto-resets (docs/reference/battle.md §8.2, §9 A11).

corridor has walls, a choke and path planning, 30 units and episodes of up to 400 steps, so 2,000
steps cover several auto-resets per copy. Each global copy g draws its random available actions
from its own generator (seeded with g), so its action sequence does not depend on the batch size.
"""

from __future__ import annotations

import numpy as np
import pytest

from depp_envs.battle import BattleEnv

MAP = "corridor"
SEED = 5
N_STEPS = 2000


def _rollout(num_envs: int, env_index_offset: int = 0, n_steps: int = N_STEPS, seed: int = SEED) -> dict[str, np.ndarray]:
    env = BattleEnv(MAP, num_envs=num_envs, env_index_offset=env_index_offset)
    rngs = [np.random.default_rng([77, env_index_offset + b]) for b in range(num_envs)]
    step = env.reset(seed=seed)
    keys = ("obs", "state", "avail", "reward", "terminated", "truncated", "won", "dead_allies", "dead_enemies", "episode_step")
    out: dict[str, list] = {k: [] for k in keys}
    for _ in range(n_steps):
        actions = np.empty((num_envs, env.n_agents), dtype=np.int64)
        for b, rng in enumerate(rngs):
            avail = step.avail_actions[b]
            actions[b] = (rng.random(avail.shape) * avail).argmax(axis=-1)
        step = env.step(actions)
        for k, v in (
            ("obs", step.obs),
            ("state", step.state),
            ("avail", step.avail_actions),
            ("reward", step.reward),
            ("terminated", step.terminated),
            ("truncated", step.truncated),
            ("won", step.info["battle_won"]),
            ("dead_allies", step.info["dead_allies"]),
            ("dead_enemies", step.info["dead_enemies"]),
            ("episode_step", step.info["episode_step"]),
        ):
            out[k].append(np.array(v, copy=True))
    return {k: np.stack(v) for k, v in out.items()}  # [T, B, ...]


@pytest.mark.slow
def test_corridor_2000_steps_same_seed_identical_and_batch_size_independent():
    a = _rollout(3)
    # several episodes ended in every copy (auto-resets inside the run)
    ends = (a["terminated"] | a["truncated"]).sum(axis=0)
    assert (ends >= 3).all()
    # same seed, same batch size: bitwise identical trajectories
    b = _rollout(3)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    # another batch size: copy 2 of the batch equals a B = 1 core with env_index_offset = 2
    d = _rollout(1, env_index_offset=2)
    for key in ("avail", "terminated", "truncated", "won", "dead_allies", "dead_enemies", "episode_step"):
        np.testing.assert_array_equal(a[key][:, 2], d[key][:, 0], err_msg=key)
    for key in ("obs", "state", "reward"):
        np.testing.assert_allclose(a[key][:, 2], d[key][:, 0], atol=1e-6, err_msg=key)
    # a different seed (same actions streams) gives a different trajectory
    assert not np.array_equal(a["obs"][:50], _rollout(3, n_steps=50, seed=SEED + 100)["obs"])
