"""The matrix-game reproduction of Hu et al. (docs/reference/algorithms.md §9.4, §10): ``depp reproduce matrix-games``.

Trains the algorithms (by default QMIX, VDN, IQL and OW-QMIX; every one with ``algos="all"``:
QMIX, VDN, IQL, Qatten, QPLEX, OW-QMIX, CW-QMIX, RIIT, VMIX, LICA and DOP) on the non-monotonic game and on its shaped version over
several seeds, and reports the learned ``Q_tot`` table at ``t = 0``, the greedy joint action and
whether it is optimal, next to the paper's tables.
"""

from __future__ import annotations

import os
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

#: the games of the reproduction, in report order: Hu et al.'s non-monotonic game (their Table 1), its
#: reshaped version, and the WQMIX paper's non-monotonic game
GAMES = {
    "nonmonotonic": "matrix_games/NonMonotonic-v0",
    "shaped": "matrix_games/NonMonotonicShaped-v0",
    "wqmix": "matrix_games/NonMonotonicWQMIX-v0",
}

#: the paper's learned QMIX tables (approximate, docs/reference/algorithms.md §9.4)
PAPER_QMIX = {
    "nonmonotonic": [[-12.0, -12.0, -12.0], [-12.0, 0.0, 0.0], [-12.0, 0.0, 0.0]],
    "shaped": [[12.0, -0.3, -0.3], [-0.3, -0.3, -0.3], [-0.3, -0.3, -0.3]],
}
PAPER_GREEDY = {"nonmonotonic": "(1, 2) — wrong", "shaped": "(0, 0) — optimal"}
#: what the papers report on each game
PAPER_FINDING = {
    "nonmonotonic": "Hu et al.: QMIX cannot represent the optimum and settles on a 0 cell.",
    "shaped": "Hu et al.: with -12 reshaped to -0.5, QMIX finds the optimum.",
    "wqmix": "Rashid et al. (WQMIX): QMIX and VDN settle on a 0 cell; OW-QMIX and CW-QMIX find (0,0).",
}

#: the default reproduction budget: the matrix preset's 32 episodes per iteration for 10,000 steps
DEFAULT_STEPS = 10_000


def _t0_inputs(model: Any) -> tuple[np.ndarray, torch.Tensor]:
    N = model.n_agents
    obs = np.zeros((1, N, model.obs_dim), dtype=np.float32)
    obs[..., 0] = 1.0  # the step counter one-hot [1, 0] before the step
    state = torch.zeros(1, model.state_dim, device=model.policy.device)
    state[0, 0] = 1.0
    return obs, state


def _joint_grid(A: int, device: torch.device) -> torch.Tensor:
    return torch.stack(torch.meshgrid(torch.arange(A), torch.arange(A), indexing="ij"), dim=-1).reshape(-1, 2).to(device)


def q_tot_table(model: Any) -> np.ndarray:
    """Learned joint values at ``t = 0`` for every joint action of a 2-agent game (``print_matrix_status``).

    Mixing algorithms give ``Q_tot(s_0, (a_0, a_1))`` through their own mixer (with Qatten's key
    features and QPLEX's joint-action attention; for WQMIX the monotonic QMIX ``Q_tot`` that acts);
    IQL (no mixer) gives ``(Q_0(a_0) + Q_1(a_1)) / 2``; actor-critics (RIIT) give their centralised
    critic on the one-hot joint action.
    """
    policy = model.policy
    N, A = model.n_agents, model.n_actions
    if N != 2:
        raise ValueError(f"q_tot_table needs a 2-agent game, got {N} agents")
    obs, state = _t0_inputs(model)
    policy.set_training_mode(False)
    if hasattr(policy, "mix_values"):  # VMIX mixes state values: report its joint policy π_0(a_0) π_1(a_1) instead
        with torch.no_grad():
            obs_t = torch.as_tensor(obs, device=state.device)[:, None]  # [1, 1, N, O]
            logits = policy.unroll_logits(obs_t, torch.zeros(1, 1, N, dtype=torch.int64, device=state.device))[0, 0]  # [N, A]
            probs = torch.softmax(logits, dim=-1)
            table = probs[0][:, None] * probs[1][None, :]
        return table.cpu().numpy().astype(np.float64)
    if hasattr(policy, "critic"):  # actor-critics: the centralised critic on the one-hot joint actions
        grid = _joint_grid(A, state.device)
        with torch.no_grad():
            obs_t = torch.as_tensor(obs, device=state.device).expand(A * A, -1, -1)
            onehot = torch.nn.functional.one_hot(grid, A).float()  # [A*A, N, A]
            table = policy.critic_value(obs_t, state.expand(A * A, -1), onehot)
        return table.view(A, A).cpu().numpy().astype(np.float64)
    qs, _ = policy.q_values(obs, np.full((1, N), -1), policy.init_hidden(N))  # [1, N, A]
    grid = _joint_grid(A, qs.device)  # [A*A, 2] joint actions
    with torch.no_grad():
        if policy.mixer is None:
            table = qs[0].gather(-1, grid.T).T.mean(dim=-1)
        else:
            obs_t = torch.as_tensor(obs, device=qs.device).expand(A * A, -1, -1)
            table = model.joint_q_values(qs.expand(A * A, -1, -1), grid, state.expand(A * A, -1), obs_t)
    return table.view(A, A).cpu().numpy().astype(np.float64)


def central_q_table(model: Any) -> np.ndarray | None:
    """WQMIX's unrestricted ``Q̂*(s_0, ·)`` table (None for algorithms without a central critic)."""
    policy = model.policy
    if not hasattr(policy, "central_unroll"):
        return None
    A = model.n_actions
    obs, state = _t0_inputs(model)
    policy.set_training_mode(False)
    with torch.no_grad():
        obs_t = torch.as_tensor(obs, device=state.device)[:, None]  # [1, 1, N, O]
        central = policy.central_unroll(obs_t, torch.zeros(1, 1, model.n_agents, dtype=torch.int64, device=state.device))[0, 0]
        grid = _joint_grid(A, state.device)
        table = model.central_q_values(central.expand(A * A, -1, -1), grid, state.expand(A * A, -1))
    return table.view(A, A).cpu().numpy().astype(np.float64)


def greedy_joint_action(model: Any) -> tuple[int, ...]:
    """The decentralised greedy joint action at ``t = 0`` (each agent's argmax)."""
    obs = np.zeros((model.n_agents, model.obs_dim), dtype=np.float32)
    obs[:, 0] = 1.0
    actions, _ = model.predict(obs, deterministic=True)
    return tuple(int(a) for a in actions)


@dataclass
class RunResult:
    """One training run on one game."""

    algo: str
    game: str
    seed: int
    table: np.ndarray
    greedy: tuple[int, ...]
    optimal: bool
    seconds: float
    extra: dict = field(default_factory=dict)


def train_one(algo: str, game: str, seed: int, steps: int = DEFAULT_STEPS, threads: int = 1, **overrides: Any) -> RunResult:
    """Train ``<algo>_matrix`` on ``game`` (a key of ``GAMES``) for ``steps`` env steps."""
    from baselines.algos import make_algo

    torch.set_num_threads(threads)
    start = time.perf_counter()
    model = make_algo(f"{algo}_matrix", env=GAMES[game], seed=seed, **overrides)
    model.learn(steps)
    table = q_tot_table(model)
    greedy = greedy_joint_action(model)
    optimal_set = model.env.optimal_joint_actions
    central = central_q_table(model)
    extra = {} if central is None else {"central_table": central}
    return RunResult(algo, game, seed, table, greedy, greedy in optimal_set, time.perf_counter() - start, extra)


def _train_star(args: tuple) -> RunResult:
    algo, game, seed, steps = args
    return train_one(algo, game, seed, steps)


#: every value-based algorithm, in report order
VALUE_BASED_ALGOS: tuple[str, ...] = ("qmix", "vdn", "iql", "qatten", "qplex", "ow_qmix", "cw_qmix")
#: the policy-based algorithms with a matrix preset
POLICY_BASED_ALGOS: tuple[str, ...] = ("riit", "vmix", "lica", "dop")
#: every algorithm, in report order (``depp reproduce matrix-games --algos all``)
ALL_ALGOS: tuple[str, ...] = VALUE_BASED_ALGOS + POLICY_BASED_ALGOS
#: the default selection: the paper's contrast (QMIX, VDN, IQL vs OW-QMIX)
DEFAULT_ALGOS: tuple[str, ...] = ("qmix", "vdn", "iql", "ow_qmix")


def resolve_algos(spec: str | tuple[str, ...] | list[str]) -> tuple[str, ...]:
    """``"all"``, ``"default"`` or comma-separated names -> a checked tuple of matrix-game algorithm names."""
    names = [a.strip().lower() for a in spec.split(",")] if isinstance(spec, str) else [a.lower() for a in spec]
    out: list[str] = []
    for name in filter(None, names):
        group = ALL_ALGOS if name == "all" else DEFAULT_ALGOS if name == "default" else (name,)
        for algo in group:
            if algo not in ALL_ALGOS:
                raise ValueError(f"unknown matrix-game algorithm {algo!r}; choose from {', '.join(ALL_ALGOS)}, 'default' or 'all'")
            if algo not in out:
                out.append(algo)
    if not out:
        raise ValueError("no algorithm selected; use e.g. --algos qmix,ow_qmix or --algos all")
    return tuple(out)


#: display names in the report
DISPLAY = {
    "qmix": "QMIX",
    "vdn": "VDN",
    "iql": "IQL",
    "qatten": "Qatten",
    "qplex": "QPLEX",
    "ow_qmix": "OW-QMIX",
    "cw_qmix": "CW-QMIX",
    "riit": "RIIT",
    "vmix": "VMIX",
    "lica": "LICA",
    "dop": "DOP",
}


def display_name(algo: str) -> str:
    """The report's name of ``algo`` (``"ow_qmix"`` -> ``"OW-QMIX"``)."""
    return DISPLAY.get(algo, algo.upper())


def run_reproduction(
    algos: tuple[str, ...] = DEFAULT_ALGOS, seeds: int = 5, steps: int = DEFAULT_STEPS, workers: int = 2, progress: bool = False
) -> list[RunResult]:
    """All (algorithm, game, seed) runs, in ``workers`` processes (one torch thread each), in report order.

    ``progress``: a bar on stderr over the runs with its ETA, and one line per finished run.
    """
    jobs = [(a, g, s, steps) for a in algos for g in GAMES for s in range(seeds)]
    bar = None
    if progress:
        import sys

        from tqdm import tqdm

        bar = tqdm(total=len(jobs), unit="run", desc="matrix games", file=sys.stderr, dynamic_ncols=True)

    def done(result: RunResult) -> None:
        if bar is not None:
            verdict = "optimal" if result.optimal else "not optimal"
            bar.write(f"{display_name(result.algo)} on the {result.game} game, seed {result.seed}: greedy {result.greedy}, {verdict}")
            bar.update(1)

    results: dict[int, RunResult] = {}
    try:
        if workers <= 1:
            for i, job in enumerate(jobs):
                results[i] = _train_star(job)
                done(results[i])
        else:
            import multiprocessing as mp
            from concurrent.futures import as_completed

            from baselines.common.processes import die_with_parent

            context = mp.get_context("spawn")
            with ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=die_with_parent, initargs=(os.getpid(),)) as pool:
                futures = {pool.submit(_train_star, job): i for i, job in enumerate(jobs)}
                for future in as_completed(futures):
                    results[futures[future]] = future.result()
                    done(results[futures[future]])
    finally:
        if bar is not None:
            bar.close()
    return [results[i] for i in range(len(jobs))]


def _table_md(table: np.ndarray | list, bold: tuple[int, int] | None = None) -> list[str]:
    arr = np.asarray(table, dtype=np.float64)
    lines = ["| | " + " | ".join(str(c) for c in range(arr.shape[1])) + " |", "|---|" + "---|" * arr.shape[1]]
    for r in range(arr.shape[0]):
        cells = []
        for c in range(arr.shape[1]):
            text = f"{arr[r, c]:.1f}"
            cells.append(f"**{text}**" if bold == (r, c) else text)
        lines.append(f"| {r} | " + " | ".join(cells) + " |")
    return lines


def report_markdown(results: list[RunResult], steps: int, seconds: float) -> str:
    """The Markdown report: per algorithm and game, the seed-median table, greedy actions and optimal fraction."""
    from matrix_games.payoffs import NON_MONOTONIC, NON_MONOTONIC_SHAPED, NON_MONOTONIC_WQMIX

    payoffs = {"nonmonotonic": NON_MONOTONIC, "shaped": NON_MONOTONIC_SHAPED, "wqmix": NON_MONOTONIC_WQMIX}
    algos = list(dict.fromkeys(r.algo for r in results))
    lines = [
        "# Matrix-game reproduction",
        "",
        "Games: Hu et al.'s non-monotonic game (their Table 1: (0,0) = 12 next to -12), its reshaped version (-12 -> -0.5), "
        "and the WQMIX paper's non-monotonic game ((0,0) = 8 next to -12).",
        "",
        f"Each algorithm trains with its `<algo>_matrix` preset (32 episodes per iteration, batch and TD(λ) as the preset, "
        f"ε from 1.0 annealed over 100k steps) for {steps:,} env steps per seed; wall time {seconds:.0f} s. "
        "Tables are the learned joint value at t = 0 (median over seeds; IQL: the mean of the two agents' utilities; "
        "OW-/CW-QMIX: the monotonic QMIX Q_tot that acts, with the central Q̂* below it; "
        "RIIT, LICA, DOP: their critic on the one-hot joint action; VMIX, which mixes state values only: its joint policy "
        "π_0(a_0)·π_1(a_1); both explore by their policies, not by ε-greedy), "
        "the greedy joint action is each agent's argmax; bold marks the most frequent greedy joint action.",
        "",
        "## Summary",
        "",
        "| algorithm | game | greedy joint action (most frequent) | greedy joint actions (per seed) | seeds that found (0,0) |",
        "|---|---|---|---|---|",
    ]
    for algo in algos:
        for game in GAMES:
            rs = [r for r in results if r.algo == algo and r.game == game]
            if not rs:
                continue
            greedy = ", ".join(f"({r.greedy[0]},{r.greedy[1]})" for r in rs)
            tally: dict[tuple, int] = {}
            for r in rs:
                tally[r.greedy] = tally.get(r.greedy, 0) + 1
            top = max(tally, key=tally.get)
            found = sum(r.greedy == (0, 0) for r in rs)
            lines.append(f"| {display_name(algo)} | {game} | ({top[0]},{top[1]}) | {greedy} | {found}/{len(rs)} ({found / len(rs):.0%}) |")
    lines += [
        "",
        "Why VDN and IQL often find (0,0) on Hu et al.'s game although they cannot represent it: at this budget exploration "
        "is still nearly uniform (ε about 0.9), and under uniform play each of an agent's three actions has the same mean "
        "payoff, -4, so their utilities tie and the greedy choice is decided by noise; on the WQMIX paper's game action 0's "
        "mean is (8 - 24) / 3 = -5.3, below the others' -4, and they settle on a 0 cell, as the WQMIX paper reports.",
    ]
    for game in GAMES:
        lines += ["", f"## {game} game", "", "Payoff:", ""]
        lines += _table_md(payoffs[game], (0, 0))
        lines += ["", PAPER_FINDING[game]]
        if game in PAPER_QMIX:
            lines += ["", f"Paper, QMIX's learned Q_tot (approximate; greedy {PAPER_GREEDY[game]}):", ""]
            lines += _table_md(PAPER_QMIX[game])
        for algo in algos:
            rs = [r for r in results if r.algo == algo and r.game == game]
            if not rs:
                continue
            median = np.median(np.stack([r.table for r in rs]), axis=0)
            votes: dict[tuple, int] = {}
            for r in rs:
                votes[r.greedy] = votes.get(r.greedy, 0) + 1
            top = max(votes, key=votes.get)
            n_opt = sum(r.optimal for r in rs)
            lines += [
                "",
                f"{display_name(algo)} (ours, median of {len(rs)} seeds; greedy {top}, optimal in {n_opt}/{len(rs)} seeds):",
                "",
            ]
            lines += _table_md(median, (int(top[0]), int(top[1])))
            centrals = [r.extra["central_table"] for r in rs if "central_table" in r.extra]
            if centrals:
                lines += ["", f"{display_name(algo)}'s unrestricted central Q̂* (median of {len(centrals)} seeds; trains the targets):", ""]
                lines += _table_md(np.median(np.stack(centrals), axis=0))
    return "\n".join(lines) + "\n"


def reproduce(
    out_dir: str | Path = "results/matrix_games",
    seeds: int = 5,
    steps: int = DEFAULT_STEPS,
    workers: int = 2,
    algos: tuple[str, ...] = DEFAULT_ALGOS,
    progress: bool = False,
) -> tuple[str, Path]:
    """Run the reproduction, write ``matrix_games.md`` and ``matrix_games.json`` to ``out_dir``; return (markdown, path).

    ``progress``: a bar on stderr over the runs (with its ETA) and a line per finished run.
    """
    import json

    from baselines.common.files import write_text_atomic

    for name, value in (("seeds", seeds), ("steps", steps), ("workers", workers)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f"{name} must be a positive int, got {value!r}")
    algos = resolve_algos(algos)
    start = time.perf_counter()
    results = run_reproduction(algos, seeds, steps, workers, progress=progress)
    seconds = time.perf_counter() - start
    text = report_markdown(results, steps, seconds)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "matrix_games.md"
    write_text_atomic(path, text)
    payload = [
        {
            "algo": r.algo,
            "game": r.game,
            "seed": r.seed,
            "table": r.table.round(4).tolist(),
            "greedy": list(r.greedy),
            "optimal": r.optimal,
            "seconds": round(r.seconds, 2),
            **({"central_table": r.extra["central_table"].round(4).tolist()} if "central_table" in r.extra else {}),
        }
        for r in results
    ]
    write_text_atomic(
        out / "matrix_games.json", json.dumps({"steps": steps, "seeds": seeds, "seconds": round(seconds, 1), "runs": payload}, indent=1)
    )
    return text, path
