"""What a policy does on a battle map: a step-by-step trace of one battle and statistics over many.

Usage:

    python scripts/battle_behaviour.py MAP POLICY [--episodes 64] [--trace-seed 3] [--no-trace] [--no-enemy-collision]

POLICY is a saved value-based model (``model.zip``, a checkpoint), ``focus_fire`` or ``random``
(uniform over the available actions). The trace
prints, per agent step, how many units of each side are alive, the box their positions span, how
many enemies are on attack-move (walking to their point or standing at it), and every agent's
action (``n`` no-op, ``s`` stop, ``N S E W`` moves, ``aK`` attack or heal target K). The
statistics are over ``--episodes`` greedy battles: wins, mean length, how the agents spend their
steps, and how the enemies spend theirs (firing in reach, chasing, on attack-move) - the numbers
docs/fidelity.md quotes when it explains how a map is won. On maps with Banelings they add when
each side first loses a Baneling and how many Banelings the agents still have at the last step
of the battles they win. ``--no-enemy-collision`` (a diagnostic,
not a rule) lets the enemy units pass through one another, to measure how much a policy gains from
enemies that stand in each other's way.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from depp_envs.battle.data.units import EFFECT_SPLASH
from depp_envs.battle.engine.kernels import ATTACK, ATTACK_MOVE

MOVES = ["n", "s", "N", "S", "E", "W"]


def make_policy(map_name: str, policy: str, num_envs: int):
    """``act(env, step, start) -> actions`` for a model file, the focus-fire script or random play."""
    from depp_envs.battle.env import BattleEnv

    if policy == "random":
        from depp_envs.battle.scripted import random_actions

        rng = np.random.default_rng(0)
        return lambda env, step, start: random_actions(step.avail_actions, rng)
    if policy == "focus_fire":
        from depp_envs.battle.scripted import focus_fire_actions

        return lambda env, step, start: focus_fire_actions(env, step.avail_actions)
    import torch

    from baselines.algos import algo_class
    from baselines.cli import _saved_algo_name

    torch.set_num_threads(1)
    model = algo_class(_saved_algo_name(policy)).load(policy, env=BattleEnv(map_name, num_envs=num_envs))
    state = {"rnn": None}

    def act(env, step, start):
        actions, state["rnn"] = model.predict(
            step.obs, state=state["rnn"], episode_start=start, deterministic=True, action_masks=step.avail_actions
        )
        return actions

    return act


def battle_env(map_name: str, num_envs: int, enemy_collision: bool = True):
    """A battle core; without ``enemy_collision`` the enemies do not collide with each other (diagnostic)."""
    from depp_envs.battle.env import BattleEnv

    env = BattleEnv(map_name, num_envs=num_envs)
    if not enemy_collision:  # the collision pass reads these per-pair tables: -1 / 0 mark "never collide"
        sim, nA = env.sim, env.sim.n_agents
        U = sim.n_units
        for field, never in (("rsum2", -1.0), ("push_weight", 0.0)):
            sim.pairs[field][nA:U, nA:U] = never
    return env


def trace(map_name: str, policy: str, seed: int, enemy_collision: bool = True) -> None:
    """Print one greedy battle step by step."""
    env = battle_env(map_name, 1, enemy_collision)
    sim, nA = env.sim, env.sim.n_agents
    act = make_policy(map_name, policy, 1)
    step = env.reset(seed=seed)
    start = np.ones(1, dtype=bool)
    for t in range(env.episode_limit):
        actions = act(env, step, start)[0]
        alive = sim.alive[0]
        text = " ".join((MOVES[a] if a < 6 else f"a{a - 6}") if alive[i] else "." for i, a in enumerate(actions))
        ax, ay = sim.x[0, :nA][alive[:nA]], sim.y[0, :nA][alive[:nA]]
        ex, ey = sim.x[0, nA:][alive[nA:]], sim.y[0, nA:][alive[nA:]]
        amove = int(np.sum(sim.order_kind[0, nA:][alive[nA:]] == ATTACK_MOVE))
        print(
            f"{t:3d} agents {alive[:nA].sum():2d} x[{ax.min():5.1f},{ax.max():5.1f}] y[{ay.min():5.1f},{ay.max():5.1f}] | "
            f"enemies {alive[nA:].sum():2d} x[{ex.min():5.1f},{ex.max():5.1f}] y[{ey.min():5.1f},{ey.max():5.1f}] "
            f"attack-move {amove:2d} | {text}"
        )
        step = env.step(actions[None])
        start = step.terminated | step.truncated
        if start[0]:
            print("won" if step.info["battle_won"][0] else "lost")
            return


def statistics(map_name: str, policy: str, episodes: int, seed: int = 77, enemy_collision: bool = True) -> dict[str, float]:
    """Greedy battles' outcome and how both sides spend their steps (each copy's first battle counts)."""
    env = battle_env(map_name, episodes, enemy_collision)
    sim, nA = env.sim, env.sim.n_agents
    act = make_policy(map_name, policy, episodes)
    step = env.reset(seed=seed)
    start = np.ones(episodes, dtype=bool)
    active = np.ones(episodes, dtype=bool)
    c = dict.fromkeys(("agent", "attack", "move", "stop", "enemy", "in_reach", "chasing", "amove", "wins", "length"), 0)
    banes = [np.flatnonzero(sim.effect[:nA] == EFFECT_SPLASH), nA + np.flatnonzero(sim.effect[nA:] == EFFECT_SPLASH)]  # per side
    first_bane_loss = np.full((episodes, 2), -1)  # the step at which each side first loses a Baneling
    banes_at_win: list[int] = []
    t = 0
    while active.any():
        actions = act(env, step, start)
        t += 1
        banes_before = sim.alive[:, banes[0]].sum(1)
        live = sim.alive[:, :nA] & active[:, None]
        c["agent"] += live.sum()
        c["attack"] += (live & (actions >= 6)).sum()
        c["move"] += (live & (actions >= 2) & (actions <= 5)).sum()
        c["stop"] += (live & (actions == 1)).sum()
        step = env.step(actions)
        e_live = sim.alive[:, nA:] & active[:, None]
        kind, target = sim.order_kind[:, nA:], np.clip(sim.order_target[:, nA:], 0, sim.n_units - 1)
        d = np.hypot(np.take_along_axis(sim.x, target, 1) - sim.x[:, nA:], np.take_along_axis(sim.y, target, 1) - sim.y[:, nA:])
        in_reach = d <= sim.reach_base[nA:] + sim.radius[target] + 1e-9
        c["enemy"] += e_live.sum()
        c["in_reach"] += (e_live & (kind == ATTACK) & in_reach).sum()
        c["chasing"] += (e_live & (kind == ATTACK) & ~in_reach).sum()
        c["amove"] += (e_live & (kind == ATTACK_MOVE)).sum()
        ended = (step.terminated | step.truncated) & active
        won = np.asarray(step.info["battle_won"]) & ended
        for side, slots in enumerate(banes):  # an ended battle's copy has reset: its last step is not seen
            lost = active & ~ended & (first_bane_loss[:, side] < 0) & ~sim.alive[:, slots].all(1)
            first_bane_loss[lost, side] = t
        banes_at_win += banes_before[won].tolist()
        c["wins"] += int(won.sum())
        c["length"] += int(active.sum())
        active &= ~ended
        start = step.terminated | step.truncated
    return {
        "battles": episodes, "wins": c["wins"], "mean_length": c["length"] / episodes,
        "agent_attack": c["attack"] / c["agent"], "agent_move": c["move"] / c["agent"], "agent_stop": c["stop"] / c["agent"],
        "enemy_in_reach": c["in_reach"] / c["enemy"], "enemy_chasing": c["chasing"] / c["enemy"],
        "enemy_attack_move": c["amove"] / c["enemy"],
        **_baneling_statistics(first_bane_loss, banes_at_win, banes[0].size),
    }  # fmt: skip


def _baneling_statistics(first_loss: np.ndarray, banes_at_win: list[int], n_banes: int) -> dict[str, float]:
    """Median step of each side's first Baneling loss, the share of battles in which the enemy loses
    one strictly first, and the agents' Banelings alive at the last step of won battles."""
    if n_banes == 0:
        return {}
    agents, enemies = first_loss[:, 0], first_loss[:, 1]
    enemy_first = (enemies >= 0) & ((agents < 0) | (enemies < agents))
    return {
        "agent_first_bane_loss": float(np.median(agents[agents >= 0])) if (agents >= 0).any() else float("nan"),
        "enemy_first_bane_loss": float(np.median(enemies[enemies >= 0])) if (enemies >= 0).any() else float("nan"),
        "enemy_loses_bane_first": float(enemy_first.mean()),
        "agent_banes_at_win": float(np.mean(banes_at_win)) if banes_at_win else float("nan"),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("map", help="battle map, e.g. 8m_vs_9m")
    parser.add_argument("policy", help="a saved model (.zip), focus_fire or random")
    parser.add_argument("--episodes", type=int, default=64)
    parser.add_argument("--trace-seed", type=int, default=3)
    parser.add_argument("--no-trace", action="store_true")
    parser.add_argument("--no-enemy-collision", action="store_true", help="diagnostic: enemies pass through each other")
    args = parser.parse_args(argv)
    collide = not args.no_enemy_collision
    if not args.no_trace:
        trace(args.map, args.policy, args.trace_seed, collide)
    stats = statistics(args.map, args.policy, args.episodes, enemy_collision=collide)
    print(f"{args.map}, {args.policy}: won {stats['wins']} of {stats['battles']} battles, mean length {stats['mean_length']:.1f} steps")
    print(f"  agents' steps: attack {stats['agent_attack']:.2f}, move {stats['agent_move']:.2f}, stop {stats['agent_stop']:.2f}")
    print(
        f"  enemies' steps: firing in reach {stats['enemy_in_reach']:.2f}, chasing {stats['enemy_chasing']:.2f}, "
        f"on attack-move {stats['enemy_attack_move']:.2f}"
    )
    if "enemy_loses_bane_first" in stats:
        print(
            f"  Banelings: the first lost at step {stats['agent_first_bane_loss']:.0f} (agents) and {stats['enemy_first_bane_loss']:.0f}"
            f" (enemies), median; the enemies lose one first in {stats['enemy_loses_bane_first']:.1%} of battles; the agents"
            f" have {stats['agent_banes_at_win']:.1f} of their Banelings at the last step of a won battle"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
