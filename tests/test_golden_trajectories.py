"""Golden trajectories: every task steps exactly as it did when the hashes were recorded.

For all 23 battle maps (SMAC's default flags and one flag-rich variant), Discrete PP (two presets)
and Continuous PP (3a and 3a-discrete), 2 copies run 1,000 batched steps with auto-resets under
fixed seeds and a fixed stream of random available actions; a SHA-256 over every returned array
(observations, states, masks, rewards, ends, alive flags and every ``info`` entry) must equal the
recorded one in ``tests/data/golden_hashes.json``. Refactoring an engine must leave these hashes
unchanged; a deliberate rule change re-records them (``python tests/test_golden_trajectories.py
--write``) in the same commit, which says why.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numpy as np
import pytest

import depp_envs
from depp_envs.battle.data.maps import map_names

GOLDEN = Path(__file__).resolve().parent / "data" / "golden_hashes.json"
STEPS = 1000
COPIES = 2
#: features, state parts and reward terms that SMAC's defaults leave off
FLAG_RICH = {
    "obs_last_action": True,
    "obs_pathing_grid": True,
    "obs_terrain_height": True,
    "obs_timestep_number": True,
    "state_timestep_number": True,
    "reward_only_positive": False,
    "reward_death_value": 7,
    "reward_defeat": -50,
}


def cases() -> dict[str, tuple[str, dict]]:
    """name -> (env id, configuration)."""
    out: dict[str, tuple[str, dict]] = {}
    for name in map_names():
        out[f"battle-{name}"] = (f"depp/Battle-{name}-v0", {})
        out[f"battle-{name}-flags"] = (f"depp/Battle-{name}-v0", FLAG_RICH)
    out["discrete_pp"] = ("depp/DiscretePP-v0", {})
    out["discrete_pp-punish"] = ("depp/DiscretePP-punish-v0", {})
    out["continuous_pp-3a"] = ("depp/ContinuousPP-3a-v0", {})
    out["continuous_pp-3a-discrete"] = ("depp/ContinuousPP-3a-discrete-v0", {})
    return out


def _update(digest, array) -> None:
    array = np.ascontiguousarray(array)
    digest.update(f"{array.dtype.str}{array.shape}".encode())
    digest.update(array.tobytes())


def trajectory_hash(env_id: str, config: dict, steps: int = STEPS, copies: int = COPIES) -> str:
    env = depp_envs.make_batched(env_id, num_envs=copies, **config)
    actions_random = np.random.default_rng(12345)
    step = env.reset(seed=2026)
    digest = hashlib.sha256()
    for _ in range(steps):
        for name in ("obs", "state", "avail_actions", "reward", "terminated", "truncated", "agent_alive"):
            _update(digest, getattr(step, name))
        for key in sorted(step.info):
            digest.update(key.encode())
            _update(digest, step.info[key])
        if env.discrete:
            scores = np.where(step.avail_actions, actions_random.random(step.avail_actions.shape), -1.0)
            actions = scores.argmax(axis=-1)
        else:
            actions = actions_random.uniform(-1.0, 1.0, (copies, env.n_agents, *env.action_space.shape)).astype(np.float32)
        step = env.step(actions)
    return digest.hexdigest()


def _recorded() -> dict[str, str]:
    return json.loads(GOLDEN.read_text())["hashes"]


def test_the_golden_file_covers_every_case():
    assert sorted(_recorded()) == sorted(cases())
    assert len([n for n in cases() if n.startswith("battle-") and not n.endswith("-flags")]) == 23


@pytest.mark.parametrize("name", sorted(cases()))
def test_trajectory_is_unchanged(name):
    env_id, config = cases()[name]
    assert trajectory_hash(env_id, config) == _recorded()[name], (
        f"{name}: the trajectory changed; if the rule change is deliberate, re-record with "
        "python tests/test_golden_trajectories.py --write and say why in the commit"
    )


if __name__ == "__main__":
    if sys.argv[1:] != ["--write"]:
        raise SystemExit("usage: python tests/test_golden_trajectories.py --write")
    hashes = {name: trajectory_hash(env_id, config) for name, (env_id, config) in sorted(cases().items())}
    text = json.dumps({"steps": STEPS, "copies": COPIES, "hashes": hashes}, indent=1, sort_keys=True) + "\n"
    GOLDEN.write_text(text)
    print(f"wrote {len(hashes)} hashes to {GOLDEN}")
