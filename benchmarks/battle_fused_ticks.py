"""Battle env steps per second with the fused tick loop against the phase-by-phase compiled kernels.

    python benchmarks/battle_fused_ticks.py [--maps 3m 5m_vs_6m 2s3z] [--num-envs 8] [--rounds 5] [--steps 300]

Two ``BattleEnv``s per map with ``kernel="numba"``: one as shipped (``BattleSim.ticks`` runs the 8
ticks of an agent step as one compiled call where it applies), one with the fused call switched
off (each tick's phases called one by one, as before). Each round steps one, then the other, for
``--steps`` steps with random available actions (``tests/battle/battle_policies.random_available``,
auto-reset included); the figures are env-steps/s per round and the per-round ratio.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "battle"))
from battle_policies import random_available  # noqa: E402

from depp_envs.battle import BattleEnv  # noqa: E402


def compare(map_name: str, num_envs: int, rounds: int, steps: int, seed: int = 0) -> dict:
    envs = {name: BattleEnv(map_name, num_envs=num_envs, kernel="numba") for name in ("fused", "phase_by_phase")}
    envs["phase_by_phase"].sim._fused_ticks = lambda: False
    fused_applies = envs["fused"].sim._fused_ticks()
    current = {name: env.reset(seed=seed) for name, env in envs.items()}
    rng = np.random.default_rng(seed)
    rates = {name: [] for name in envs}
    for _ in range(rounds):
        for name, env in envs.items():
            step, t0 = current[name], time.perf_counter()
            for _ in range(steps):
                step = env.step(random_available(step.avail_actions, rng))
            rates[name].append(steps * num_envs / (time.perf_counter() - t0))
            current[name] = step
    return {
        "map": map_name,
        "num_envs": num_envs,
        "fused_applies": fused_applies,
        **{f"{name}_env_steps_per_s": [round(r) for r in values] for name, values in rates.items()},
        "ratio_per_round": [round(a / b, 2) for a, b in zip(rates["fused"], rates["phase_by_phase"])],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--maps", nargs="+", default=["3m", "5m_vs_6m", "2s3z"])
    parser.add_argument("--num-envs", type=int, default=8)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--steps", type=int, default=300)
    args = parser.parse_args()
    load = os.getloadavg()[0]
    out = [compare(m, args.num_envs, args.rounds, args.steps) for m in args.maps]
    print(json.dumps({"results": out, "load_average_1min": [load, os.getloadavg()[0]]}, indent=1))


if __name__ == "__main__":
    main()
