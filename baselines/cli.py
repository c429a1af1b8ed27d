"""The ``depp`` command line.

depp envs               every registered env id with its agents, spaces and episode limit
depp envs --markdown    the same as a Markdown table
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


_EXAMPLE_KWARGS = {"matrix_games/Custom-v0": {"payoff": [[1.0, 0.0], [0.0, 1.0]]}}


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
                "description": spec.description + (" (shown with an example payoff)" if example else ""),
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
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``depp`` console script."""
    args = build_parser().parse_args(argv)
    if args.command == "envs":
        _print_envs(args.markdown)
    return 0


if __name__ == "__main__":
    sys.exit(main())
