"""Throughput of JaxMARL's SMAX (HeuristicEnemySMAX, random valid actions, jitted, CPU).

Run inside the virtualenv made by ``benchmarks/smax_reference.sh`` (jaxmarl 0.2.0 + CPU jax); it is
an optional comparison for docs/benchmarks.md, never imported by depp-marl.

    python benchmarks/smax_throughput.py --maps 3m 5m_vs_6m 27m_vs_30m --batch-sizes 64 512 2048 8192

Each measurement jit-compiles a ``lax.scan`` of ``--steps`` batched steps (``vmap`` over B
environments, auto-reset included as in SMAX's ``step``), runs it once to warm up, then times
``--repeats`` runs and reports the median env-steps/s.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time


def bench(map_name: str, batch: int, steps: int, repeats: int, seed: int) -> float:
    import jax
    import jax.numpy as jnp
    from jaxmarl import make
    from jaxmarl.environments.smax import map_name_to_scenario

    env = make("HeuristicEnemySMAX", scenario=map_name_to_scenario(map_name))
    agents = env.agents

    def random_valid(key, avail):
        # avail: dict agent -> [B, n_actions]; uniform over the valid ones
        keys = jax.random.split(key, len(agents))
        out = {}
        for k, a in zip(keys, agents):
            logits = jnp.where(avail[a] > 0, 0.0, -1e9)
            out[a] = jax.random.categorical(k, logits, axis=-1)
        return out

    v_reset = jax.vmap(env.reset)
    v_step = jax.vmap(env.step)
    v_avail = jax.vmap(env.get_avail_actions)

    def run(key):
        keys = jax.random.split(key, batch)
        _obs, state = v_reset(keys)

        def body(carry, _):
            key, state = carry
            key, k_act, k_step = jax.random.split(key, 3)
            actions = random_valid(k_act, v_avail(state))
            _obs, state, _rew, _done, _info = v_step(jax.random.split(k_step, batch), state, actions)
            return (key, state), None

        (key, state), _ = jax.lax.scan(body, (key, state), None, length=steps)
        return state

    run = jax.jit(run)
    key = jax.random.PRNGKey(seed)
    jax.block_until_ready(run(key))  # compile + warm up
    rates = []
    for r in range(repeats):
        start = time.perf_counter()
        jax.block_until_ready(run(jax.random.PRNGKey(seed + r + 1)))
        rates.append(batch * steps / (time.perf_counter() - start))
    return statistics.median(rates)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--maps", nargs="+", default=["3m", "5m_vs_6m", "27m_vs_30m"])
    parser.add_argument("--batch-sizes", type=int, nargs="+", default=[64, 512, 2048, 8192])
    parser.add_argument("--steps", type=int, default=100)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    import jax

    print(f"Machine: {platform.processor() or platform.machine()}, jax {jax.__version__}, devices {jax.devices()}")
    print("| map | B | SMAX env-steps/s |")
    print("|---|---:|---:|")
    for m in args.maps:
        for b in args.batch_sizes:
            rate = bench(m, b, args.steps, args.repeats, args.seed)
            print(f"| {m} | {b} | {rate:,.0f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
