"""Cold start: how long a fresh Python process takes to import, make, reset and step an env.

    python benchmarks/cold_start.py [--ids depp/Battle-3m-v0 depp/DiscretePP-v0] [--repeats 3] [--python PATH]
                                    [--tree OTHER_CHECKOUT --tree . --rounds 2]

Two situations, each in new processes:

- *first env after a fresh install*: the package is copied into a temporary folder without any
  compiled-kernel cache (numba's on-disk cache lives next to the sources), so the first process
  compiles every kernel the env uses; the next processes find them cached;
- *a fresh process* with the cache in place (every SuperSuit / epymarl / RLlib worker pays this).

Each process runs ``import depp_envs; env = depp_envs.make(id); env.reset(seed=0)`` (the PettingZoo
env a worker builds), or builds a batch of 8 copies and steps it once (what training starts with),
and is timed from its start to its exit by the parent: wall seconds, and in parentheses the CPU
seconds the process used (user + system), which other load on a shared machine changes much less.
With ``--tree`` (given twice or more) the packages of each checkout are measured in turn, ``--rounds``
times, so that an old and a new tree are compared as alternated pairs in one run. ``--python`` names the interpreter of the
environment to measure (default: this one), e.g. a virtual environment with only the user install
``pip install "depp-marl[fast]"``, whose imports are what a worker process pays. mpe2's
``simple_spread_v4.parallel_env()`` (the current version of ``simple_spread``) is measured the same way as a reference, when installed.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("depp_envs", "matrix_games", "baselines")

DEPP_SNIPPET = """
import depp_envs
env = depp_envs.make({env_id!r})
env.reset(seed=0)
"""

#: what training starts with: a batch of 8 copies, reset and stepped once (every kernel of a step compiles)
BATCHED_SNIPPET = """
import depp_envs
env = depp_envs.make_batched({env_id!r}, num_envs=8)
step = env.reset(seed=0)
env.step(step.avail_actions.argmax(axis=-1) if env.discrete else step.obs[..., :2] * 0)
"""

MPE_SNIPPET = """
from mpe2 import simple_spread_v4
env = simple_spread_v4.parallel_env()
env.reset(seed=0)
"""


def run_fresh(snippet: str, pythonpath: str | None, python: str = sys.executable) -> tuple[float, float]:
    """Wall and CPU seconds of a new interpreter (``python``) from its start to the end of ``snippet``."""
    env = dict(os.environ)
    if pythonpath is not None:
        env["PYTHONPATH"] = pythonpath
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    # run outside the repository: with -c the working directory comes first on sys.path
    subprocess.run([python, "-c", snippet], check=True, env=env, capture_output=True, cwd=tempfile.gettempdir())
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)


def fresh_copy(root: Path = ROOT) -> Path:
    """The packages of checkout ``root`` copied into a new temporary folder, without ``__pycache__``
    and numba's cache files (no compiled kernels)."""
    folder = Path(tempfile.mkdtemp(prefix="depp-cold-"))
    for package in PACKAGES:
        shutil.copytree(root / package, folder / package, ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    return folder


def _cell(wall: float, cpu: float, digits: int) -> str:
    return f"{wall:.{digits}f} ({cpu:.{digits}f})"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ids", nargs="+", default=["depp/Battle-3m-v0", "depp/DiscretePP-v0"])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--python", default=sys.executable, help="interpreter of the environment to measure depp-marl in")
    parser.add_argument("--tree", dest="trees", action="append", type=Path, default=None, help="a checkout to measure (default: this one)")
    parser.add_argument("--rounds", type=int, default=1, help="with several --tree: how often each is measured, alternated")
    args = parser.parse_args(argv)
    if args.repeats < 1 or args.rounds < 1:
        parser.error(f"--repeats and --rounds must be >= 1, got {args.repeats} and {args.rounds}")
    trees = [tree.resolve() for tree in args.trees] if args.trees else [ROOT]
    for tree in trees:
        if not all((tree / package / "__init__.py").is_file() for package in PACKAGES):
            parser.error(f"--tree {tree}: not a depp-marl checkout (needs {', '.join(PACKAGES)})")
    print(f"depp-marl measured with {args.python}; mpe2 with {sys.executable}; wall seconds (CPU seconds)")
    tree_column = "| tree " if len(trees) > 1 else ""
    print(f"{tree_column}| what | first process after a fresh install (s) | fresh processes, cache in place (s) |")
    print("|---" * (3 + (len(trees) > 1)) + "|")
    for env_id in args.ids:
        for what, template in (("import, make, reset", DEPP_SNIPPET), ("8 copies: import, make, reset, step", BATCHED_SNIPPET)):
            snippet = template.format(env_id=env_id)
            for _ in range(args.rounds if len(trees) > 1 else 1):
                for tree in trees:
                    folder = fresh_copy(tree)
                    try:
                        first = run_fresh(snippet, str(folder), args.python)
                        warm = [run_fresh(snippet, str(folder), args.python) for _ in range(args.repeats)]
                    finally:
                        shutil.rmtree(folder, ignore_errors=True)
                    name = f"| {tree} " if len(trees) > 1 else ""
                    print(f"{name}| `{env_id}`, {what} | {_cell(*first, 1)} | {' / '.join(_cell(*w, 2) for w in warm)} |", flush=True)
    try:
        import mpe2  # noqa: F401
    except ImportError:
        print("| mpe2 simple_spread_v4 | (mpe2 not installed) | |")
    else:
        mpe = [run_fresh(MPE_SNIPPET, None) for _ in range(args.repeats)]
        cells = " / ".join(_cell(*w, 2) for w in mpe)
        print(f"{'| mpe2 ' if len(trees) > 1 else ''}| mpe2 `simple_spread_v4.parallel_env()`, import, make, reset | - | {cells} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
