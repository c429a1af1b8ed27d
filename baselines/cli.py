"""The ``depp`` command line.

depp envs                               every registered env id with its agents, spaces and episode limit
depp envs --markdown                    the same as a Markdown table
depp train ALGO --env ID [--preset NAME] [--set key=value ...] [--seed N] [--out DIR] [--steps N]
                                        train with periodic evaluation, checkpoints, logs and results.json
depp eval CHECKPOINT --env ID [--episodes N] [--render]
                                        greedy evaluation of a saved model
depp reproduce matrix-games [--out DIR] [--seeds 5] [--steps N] [--workers 2] [--algos LIST|all]
                                        value-based and policy-based algorithms on the non-monotonic matrix games (Hu et al.)
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence


def _space_text(space) -> str:
    from gymnasium import spaces

    if isinstance(space, spaces.Discrete):
        return f"Discrete({space.n})"
    if isinstance(space, spaces.Box):
        return f"Box{tuple(space.shape)}"
    return str(space)


_EXAMPLE_KWARGS = {
    "matrix_games/Custom-v0": {"payoff": [[1.0, 0.0], [0.0, 1.0]]},
    # a user-defined battle map (docs/battle.md); the listing shows the ids' sizes with this example
    "depp/Battle-custom-v0": {
        "map": {
            "allies": [{"point": [9, 16], "units": {"marine": 3}}],
            "enemies": [{"point": [23, 16], "units": {"marine": 3}}],
            "limit": 60,
        }
    },
}


def env_rows() -> list[dict[str, str]]:
    """One row per registered id: agents, observation/state/action spaces, episode limit, description."""
    import depp_envs
    from depp_envs.core.registration import registered_ids, task_spec

    rows = []
    for env_id in registered_ids():
        spec = task_spec(env_id)
        example = _EXAMPLE_KWARGS.get(env_id, {})
        env = depp_envs.make_batched(env_id, num_envs=1, **example)
        agents = env.possible_agents
        agent_text = f"{len(agents)} ({agents[0]}..{agents[-1]})" if len(agents) > 2 else f"{len(agents)} ({', '.join(agents)})"
        rows.append(
            {
                "id": env_id,
                "agents": agent_text,
                "obs": _space_text(env.observation_space),
                "state": _space_text(env.state_space),
                "actions": _space_text(env.action_space),
                "episode_limit": str(env.episode_limit),
                "description": spec.description + (f" (shown with an example {next(iter(example))})" if example else ""),
            }
        )
        env.close()
    return rows


def _print_envs(markdown: bool) -> None:
    rows = env_rows()
    columns = ["id", "agents", "obs", "state", "actions", "episode_limit", "description"]
    if markdown:
        print("| " + " | ".join(columns) + " |")
        print("|" + "---|" * len(columns))
        for row in rows:
            print("| " + " | ".join(f"`{row[c]}`" if c == "id" else row[c] for c in columns) + " |")
        return
    widths = {c: max(len(c), *(len(r[c]) for r in rows)) for c in columns[:-1]}
    print("  ".join(c.ljust(widths[c]) for c in columns[:-1]) + "  description")
    for row in rows:
        print("  ".join(row[c].ljust(widths[c]) for c in columns[:-1]) + "  " + row["description"])


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``depp`` (sub-commands grow with the package)."""
    parser = argparse.ArgumentParser(prog="depp", description="depp-marl: cooperative MARL benchmarks and baselines")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    envs = sub.add_parser("envs", help="list every registered env id with its agents, spaces and episode limit")
    envs.add_argument("--markdown", action="store_true", help="print a Markdown table")

    train = sub.add_parser("train", help="train an algorithm on an env id")
    train.add_argument("algo", help="algorithm: " + ", ".join(_algo_names()))
    train.add_argument("--env", required=True, help="registered env id, e.g. depp/DiscretePP-v0")
    train.add_argument("--preset", default=None, help="preset name (default: the algorithm's own preset)")
    train.add_argument(
        "--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help="override a preset key (YAML value)"
    )
    train.add_argument("--env-kwarg", dest="env_kwargs", action="append", default=[], metavar="KEY=VALUE", help="env configuration key")
    train.add_argument("--seed", type=int, default=0)
    train.add_argument("--steps", type=int, default=None, help="total env steps (default: the preset's t_max)")
    train.add_argument("--out", default=None, help="output folder (default: runs/<algo>-<env>-s<seed>)")
    train.add_argument("--eval-episodes", type=int, default=None, help="episodes per evaluation (default: test_nepisode)")
    train.add_argument("--eval-every", type=int, default=None, help="env steps between evaluations (default: test_interval)")
    train.add_argument("--checkpoint-every", type=int, default=100_000, help="env steps between checkpoints")
    train.add_argument("--no-progress", action="store_true", help="no progress bar")
    train.add_argument("--device", default="auto")
    train.add_argument("--verbose", type=int, default=0)
    train.add_argument("--threads", type=int, default=1, help="torch CPU threads (1 is fastest for these small networks)")

    ev = sub.add_parser("eval", help="evaluate a saved model greedily")
    ev.add_argument("checkpoint", help="a model .zip written by depp train or model.save")
    ev.add_argument("--env", required=True, help="registered env id")
    ev.add_argument("--env-kwarg", dest="env_kwargs", action="append", default=[], metavar="KEY=VALUE")
    ev.add_argument("--episodes", type=int, default=20)
    ev.add_argument("--seed", type=int, default=0)
    ev.add_argument("--render", action="store_true", help="render one episode in a window (pygame-ce)")

    rep = sub.add_parser("reproduce", help="reproduce a result of the paper")
    rep_sub = rep.add_subparsers(dest="experiment", required=True, metavar="EXPERIMENT")
    mg = rep_sub.add_parser("matrix-games", help="the algorithms on the non-monotonic matrix game and its shaped version")
    mg.add_argument("--out", default="results/matrix_games", help="folder for matrix_games.md / .json")
    mg.add_argument("--seeds", type=int, default=5)
    mg.add_argument("--steps", type=int, default=None, help="env steps per run (default 10,000)")
    mg.add_argument("--workers", type=int, default=2, help="parallel processes (one torch thread each)")
    mg.add_argument(
        "--algos",
        default="default",
        help="comma-separated algorithms among qmix, vdn, iql, qatten, qplex, ow_qmix, cw_qmix, riit, vmix, lica, dop; "
        "'all' for every one; 'default' (qmix,vdn,iql,ow_qmix) keeps the run under 3 minutes on 2 cores",
    )
    return parser


def _algo_names() -> list[str]:
    from baselines.algos import ALGOS

    return list(ALGOS)


def _parse_pairs(pairs: list[str], what: str) -> dict:
    import yaml

    out = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise SystemExit(f"depp: {what} expects KEY=VALUE, got {pair!r}")
        out[key.strip()] = yaml.safe_load(value)
    return out


def _train(args: argparse.Namespace) -> int:
    import json
    import time
    from pathlib import Path

    import torch
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback
    from stable_baselines3.common.logger import configure

    from baselines.algos import algo_class
    from baselines.common.evaluation import MultiAgentEvalCallback
    from baselines.configs import load_preset

    torch.set_num_threads(max(1, args.threads))
    cls = algo_class(args.algo)
    preset_name = args.preset or cls.algo_name
    preset = load_preset(preset_name)
    if preset["algo"] != cls.algo_name:
        raise SystemExit(f"depp: preset {preset_name!r} is for {preset['algo']!r}, not {cls.algo_name!r}")
    overrides = _parse_pairs(args.overrides, "--set")
    env_kwargs = _parse_pairs(args.env_kwargs, "--env-kwarg")
    out = Path(args.out or f"runs/{cls.algo_name}-{args.env.replace('/', '_')}-s{args.seed}")
    out.mkdir(parents=True, exist_ok=True)
    try:
        import tensorboard  # noqa: F401

        formats = ["stdout", "csv", "tensorboard"]
    except ImportError:
        formats = ["stdout", "csv"]
    model = cls.from_preset(
        preset_name, env=args.env, seed=args.seed, device=args.device, verbose=args.verbose, env_kwargs=env_kwargs, **overrides
    )
    model.set_logger(configure(str(out), formats))
    total = int(args.steps if args.steps is not None else model.t_max)
    num_envs = model.env.num_envs
    eval_every = max(1, int(args.eval_every if args.eval_every is not None else model.test_interval) // num_envs)
    eval_cb = MultiAgentEvalCallback(
        args.env, n_eval_episodes=int(args.eval_episodes or model.test_nepisode), eval_freq=eval_every,
        log_path=str(out), best_model_save_path=str(out), verbose=1, seed=args.seed + 10_000,
    )  # fmt: skip
    ckpt_cb = CheckpointCallback(
        save_freq=max(1, args.checkpoint_every // num_envs), save_path=str(out / "checkpoints"), name_prefix=cls.algo_name
    )
    progress = not args.no_progress
    if progress:
        try:
            import rich  # noqa: F401
            import tqdm  # noqa: F401
        except ImportError:
            print("depp: progress bar needs tqdm and rich (pip install depp-marl[progress]); continuing without it")
            progress = False
    config = {
        "algo": cls.algo_name,
        "preset": preset_name,
        "env": args.env,
        "env_kwargs": env_kwargs,
        "seed": args.seed,
        "total_timesteps": total,
        "overrides": overrides,
    }
    (out / "config.json").write_text(json.dumps(config, indent=1, default=str))
    start = time.perf_counter()
    model.learn(total, callback=CallbackList([ckpt_cb, eval_cb]), log_interval=max(1, 1000 // max(model.n_envs, 1)), progress_bar=progress)
    seconds = time.perf_counter() - start
    model.save(out / "model.zip")
    final = eval_cb.evaluate_now()
    history = [
        {"timesteps": t, "mean_reward": float(sum(r) / len(r))} for t, r in zip(eval_cb.evaluations_timesteps, eval_cb.evaluations_results)
    ]
    results = {
        **config,
        "num_timesteps": model.num_timesteps,
        "episodes": model._episode_num,
        "gradient_steps": model._n_updates,
        "seconds": round(seconds, 2),
        "env_steps_per_second": round(model.num_timesteps / max(seconds, 1e-9), 1),
        "final_eval": final,
        "evaluations": history,
        "model": str(out / "model.zip"),
    }
    (out / "results.json").write_text(json.dumps(results, indent=1, default=str))
    print(
        f"depp: trained {cls.__name__} on {args.env} for {model.num_timesteps} steps in {seconds:.1f} s; results in {out / 'results.json'}"
    )
    return 0


def _saved_algo_name(path: str) -> str:
    import json
    import zipfile

    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data").decode())
    except (OSError, KeyError, zipfile.BadZipFile, ValueError) as error:
        raise SystemExit(f"depp: {path} is not a saved model ({error})") from error
    name = data.get("algo_name")
    if not isinstance(name, str):
        raise SystemExit(f"depp: {path} was not written by a depp-marl algorithm (no algo_name)")
    return name


def _eval(args: argparse.Namespace) -> int:
    import json

    import numpy as np
    import torch

    from baselines.algos import algo_class
    from baselines.common.evaluation import evaluate

    torch.set_num_threads(1)
    cls = algo_class(_saved_algo_name(args.checkpoint))
    env_kwargs = _parse_pairs(args.env_kwargs, "--env-kwarg")
    model = cls.load(args.checkpoint, env=_make_eval_env(args.env, env_kwargs))
    summary = evaluate(model, model.env, n_eval_episodes=args.episodes, seed=args.seed)
    print(json.dumps({"checkpoint": args.checkpoint, "env": args.env, **summary}, indent=1))
    if args.render:
        import depp_envs

        env = depp_envs.make(args.env, render_mode="human", **env_kwargs)
        obs, infos = env.reset(seed=args.seed)
        state, start, done = None, np.ones(1, bool), False
        agents = list(env.possible_agents)
        while not done:
            o = np.stack([obs.get(a, np.zeros(model.obs_dim, np.float32)) for a in agents])
            masks = np.stack([infos.get(a, {}).get("action_mask", np.eye(model.n_actions)[0]) for a in agents]).astype(bool)
            actions, state = model.predict(o, state=state, episode_start=start, deterministic=True, action_masks=masks)
            start = np.zeros(1, bool)
            obs, _, terms, truncs, infos = env.step({a: int(actions[i]) for i, a in enumerate(agents) if a in env.agents})
            done = not env.agents
        env.close()
    return 0


def _make_eval_env(env_id: str, env_kwargs: dict):
    import depp_envs

    return depp_envs.make_batched(env_id, num_envs=1, **env_kwargs)


def _reproduce(args: argparse.Namespace) -> int:
    from baselines.experiments.matrix_games import DEFAULT_STEPS, reproduce, resolve_algos

    try:
        algos = resolve_algos(args.algos)
    except ValueError as error:
        raise SystemExit(f"depp: {error}") from error
    text, path = reproduce(args.out, seeds=args.seeds, steps=args.steps or DEFAULT_STEPS, workers=args.workers, algos=algos)
    print(text)
    print(f"depp: report written to {path}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``depp`` console script."""
    args = build_parser().parse_args(argv)
    if args.command == "envs":
        _print_envs(args.markdown)
    elif args.command == "train":
        return _train(args)
    elif args.command == "eval":
        return _eval(args)
    elif args.command == "reproduce":
        return _reproduce(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
