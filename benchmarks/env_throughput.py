"""Environment throughput: env-steps/s and agent-steps/s of registered ids over batch sizes.

Random available actions (uniform over each agent's mask; a pool of pre-drawn priorities keeps
the policy cheap), auto-reset included, warm-up excluded, median over repeats, peak RSS.

    python benchmarks/env_throughput.py depp/DiscretePP-v0 --batch-sizes 1 256 4096 --markdown
    python benchmarks/env_throughput.py matrix_games/NonMonotonic-v0 --api parallel
    python benchmarks/env_throughput.py --maps all --batch-sizes 1 64 1024 --env-steps 2000 --min-steps 10 --markdown --best

``--maps`` adds battle maps by name (``depp/Battle-<map>-v0``; ``all`` = every registered map);
``--best`` adds, per env id, a table row for its fastest batch size.

``--api batched`` times the batched core; ``--api parallel`` the PettingZoo ParallelEnv (B = 1,
dict actions built per step, reset when the episode ends); ``--api gym`` the joint gymnasium.Env.
"""

from __future__ import annotations

import argparse
import platform
import resource
import statistics
import sys
import time

import numpy as np

import depp_envs
from depp_envs.core.registration import task_spec


def _peak_rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _random_policy(env, rng: np.random.Generator, pool: int = 16):
    """A function avail -> actions, uniform over each agent's available actions, cheap per step.

    Discrete: each agent's mask is packed into an integer m (one bit per action); a table holds,
    for every m and every r in 0..R-1 (R divisible by 1..n_actions), the (r mod count(m))-th
    available action, so that a pre-drawn uniform r gives a uniform available action in one lookup.
    Tasks with more than 8 actions (battle maps) use the argmax of pre-drawn priorities instead.
    """
    if not env.discrete:
        low, high = env.action_space.low, env.action_space.high
        draws = rng.uniform(low, high, size=(pool, env.num_envs, env.n_agents, *env.action_space.shape)).astype(np.float32)
        counter = [0]

        def continuous(_avail):
            counter[0] += 1
            return draws[counter[0] % pool]

        return continuous
    counter = [0]
    A = env.n_actions
    if A <= 8:
        R = int(np.lcm.reduce(np.arange(1, A + 1)))
        table = np.zeros((1 << A, R), dtype=np.int64)
        for m in range(1, 1 << A):
            available = [a for a in range(A) if m >> a & 1]
            table[m] = [available[r % len(available)] for r in range(R)]
        table = table.reshape(-1)
        offsets = rng.integers(0, R, size=(pool, env.num_envs, env.n_agents))
        code = np.empty((env.num_envs, env.n_agents), dtype=np.int64)
        bit_weights = (1 << np.arange(A)).astype(np.uint8)

        def lookup(avail):
            counter[0] += 1
            np.multiply(np.matmul(avail.view(np.uint8), bit_weights), R, out=code, dtype=np.int64)
            np.add(code, offsets[counter[0] % pool], out=code)
            return table.take(code)

        return lookup
    priorities = rng.random((pool, env.num_envs, env.n_agents, A)).astype(np.float32) + 1.0
    buffer = np.empty((env.num_envs, env.n_agents, A), dtype=np.float32)

    def discrete(avail):
        counter[0] += 1
        np.multiply(priorities[counter[0] % pool], avail, out=buffer)
        return buffer.argmax(axis=2)

    return discrete


def bench_batched(env_id: str, batch_size: int, steps: int, warmup: int, repeats: int, seed: int, kwargs: dict) -> list[float]:
    env = depp_envs.make_batched(env_id, num_envs=batch_size, copy_outputs=False, **kwargs)
    step = env.reset(seed=seed)
    policy = _random_policy(env, np.random.default_rng(seed))
    avail = step.avail_actions
    for _ in range(warmup):
        avail = env.step(policy(avail)).avail_actions
    rates = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(steps):
            avail = env.step(policy(avail)).avail_actions
        rates.append(batch_size * steps / (time.perf_counter() - start))
    env.close()
    return rates


def bench_parallel(env_id: str, steps: int, warmup: int, repeats: int, seed: int, kwargs: dict) -> list[float]:
    env = depp_envs.make(env_id, **kwargs)
    rng = np.random.default_rng(seed)
    _obs, infos = env.reset(seed=seed)
    discrete = env.core.discrete

    # uniform over each agent's available actions: a pre-drawn integer r in 0..R-1 (R divisible by
    # every possible count of available actions) picks entry r mod count of the mask's action list,
    # looked up by the mask's bytes, so the policy costs little next to the env's step
    n_actions = env.core.n_actions if discrete else 0
    R = int(np.lcm.reduce(np.arange(1, n_actions + 1))) if discrete else 1
    draws = rng.integers(0, R, size=(4096, len(env.possible_agents))).tolist()
    choices: dict[bytes, list[int]] = {}
    counter = [0]

    def act(infos):
        if discrete:
            counter[0] += 1
            row = draws[counter[0] % 4096]
            out = {}
            for k, a in enumerate(env.agents):
                mask = infos[a]["action_mask"]
                key = mask.tobytes()
                available = choices.get(key)
                if available is None:
                    available = choices[key] = np.flatnonzero(mask).tolist()
                out[a] = available[row[k] % len(available)]
            return out
        return {a: env.action_space(a).sample() for a in env.agents}

    def run(n):
        nonlocal infos
        for _ in range(n):
            _obs, _rew, _term, _trunc, infos = env.step(act(infos))
            if not env.agents:
                _obs, infos = env.reset()

    run(warmup)
    rates = []
    for _ in range(repeats):
        start = time.perf_counter()
        run(steps)
        rates.append(steps / (time.perf_counter() - start))
    return rates


def bench_gym(env_id: str, steps: int, warmup: int, repeats: int, seed: int, kwargs: dict) -> list[float]:
    import gymnasium as gym

    env = gym.make(env_id, **kwargs)
    env.reset(seed=seed)
    env.action_space.seed(seed)

    def run(n):
        for _ in range(n):
            _obs, _r, term, trunc, _info = env.step(env.action_space.sample())
            if term or trunc:
                env.reset()

    run(warmup)
    rates = []
    for _ in range(repeats):
        start = time.perf_counter()
        run(steps)
        rates.append(steps / (time.perf_counter() - start))
    return rates


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("env_ids", nargs="*", help="registered ids, e.g. depp/DiscretePP-v0")
    parser.add_argument("--maps", nargs="+", default=[], metavar="MAP", help="battle map names (or 'all'), added as depp/Battle-<map>-v0")
    parser.add_argument("--api", choices=["batched", "parallel", "gym"], default="batched")
    parser.add_argument("--batch-sizes", type=int, nargs="+", default=[1, 16, 256, 4096], help="batched API only")
    parser.add_argument("--steps", type=int, default=0, help="steps per repeat (default: about --env-steps / B, at least --min-steps)")
    parser.add_argument("--env-steps", type=int, default=200_000, help="env-steps per repeat when --steps is not given")
    parser.add_argument("--min-steps", type=int, default=50, help="at least this many steps per repeat when --steps is not given")
    parser.add_argument("--best", action="store_true", help="also report each env id's fastest batch size")
    parser.add_argument("--warmup", type=int, default=10)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--markdown", action="store_true", help="print a Markdown table")
    parser.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE", help="env keyword arguments (Python literals)")
    args = parser.parse_args(argv)

    import ast

    kwargs = {}
    for item in args.set:
        key, _, value = item.partition("=")
        try:
            kwargs[key] = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            kwargs[key] = value

    env_ids = list(args.env_ids)
    if args.maps:
        from depp_envs.battle import map_names

        known = map_names()
        names = known if args.maps == ["all"] else args.maps
        unknown = [m for m in names if m not in known]
        if unknown:
            parser.error(f"--maps: unknown battle maps {unknown}; known: {', '.join(known)} (or 'all')")
        env_ids += [f"depp/Battle-{m}-v0" for m in names]
    if not env_ids:
        parser.error("give at least one env id or --maps")
    rows = []
    for env_id in env_ids:
        spec = task_spec(env_id)
        n_agents = depp_envs.make_batched(env_id, 1, **kwargs).n_agents
        sizes = args.batch_sizes if args.api == "batched" else [1]
        for batch_size in sizes:
            if args.api == "batched":
                steps = args.steps or max(args.min_steps, args.env_steps // batch_size)
                rates = bench_batched(env_id, batch_size, steps, args.warmup, args.repeats, args.seed, kwargs)
            elif args.api == "parallel":
                steps = args.steps or 5000
                rates = bench_parallel(env_id, steps, args.warmup, args.repeats, args.seed, kwargs)
            else:
                steps = args.steps or 5000
                rates = bench_gym(env_id, steps, args.warmup, args.repeats, args.seed, kwargs)
            median = statistics.median(rates)
            rows.append((spec.env_id, args.api, batch_size, median, median * n_agents, _peak_rss_mib(), steps))
            if not args.markdown:
                print(
                    f"{spec.env_id:40s} {args.api:8s} B={batch_size:6d}  {median:14,.0f} env-steps/s  "
                    f"{median * n_agents:14,.0f} agent-steps/s  peak RSS {_peak_rss_mib():7.0f} MiB",
                    flush=True,
                )
    if args.markdown:
        print(f"Machine: {platform.processor() or platform.machine()}, Python {platform.python_version()}, numpy {np.__version__}")
        print(f"Command: python benchmarks/env_throughput.py {' '.join(argv if argv is not None else sys.argv[1:])}\n")
        print("| env id | API | B | env-steps/s | agent-steps/s | peak RSS (MiB) | steps x repeats |")
        print("|---|---|---:|---:|---:|---:|---:|")
        for env_id, api, b, median, agent_rate, rss, steps in rows:
            print(f"| `{env_id}` | {api} | {b} | {median:,.0f} | {agent_rate:,.0f} | {rss:,.0f} | {steps} x {args.repeats} |")
    if args.best:
        best: dict[str, tuple] = {}
        for row in rows:
            if row[0] not in best or row[3] > best[row[0]][3]:
                best[row[0]] = row
        if args.markdown:
            print("\n| env id | best B | env-steps/s |")
            print("|---|---:|---:|")
        for env_id, _api, b, median, *_ in best.values():
            print(f"| `{env_id}` | {b} | {median:,.0f} |" if args.markdown else f"best: {env_id:40s} B={b:6d}  {median:14,.0f} env-steps/s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
