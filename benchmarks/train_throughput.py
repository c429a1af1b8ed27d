"""QMIX training throughput: env-steps/s of collection + updates, their split, and one gradient step.

    python benchmarks/train_throughput.py [--env depp/Battle-3m-v0] [--iterations 40] [--threads 1]
        [--skip-training | --collection-only [--compare-acting] | --env-batch-step] [--no-retain-memory]

Settings: the paper's ``qmix`` preset (8 envs, batch 128 episodes, buffer 5000, GRU 64, TD(λ) 0.6).
The buffer is first filled with 128 episodes (warm-up, not timed); then ``--iterations``
iterations of "collect 8 episodes + 1 gradient step" are timed. The gradient step is
``train()`` on a fixed batch of 128 full episodes of 50 steps with 2 agents (``depp/DiscretePP-v0``
with 2 predators and a 50-step limit, so 51 stored indices).

The same run also times a plain reference gradient step on the same batch shape and network
sizes, written the way epymarl / pymarl2 structure it (a ``GRUCell`` loop over time for the
online and the target agents, hypernetworks as ``nn.Sequential`` with ``bmm`` mixing on every
index, the TD(λ) recursion step by step, masked loss, clipping, Adam): the issue's reference
figure (about 120 ms on its 2-core machine) comes from that structure. The two take turns:
``--grad-rounds`` rounds of ``--grad-repeats`` calls each, and the median over rounds of the
per-round ratio is the comparable figure on a shared machine.

As ``depp train``, the process keeps freed memory for reuse
(:func:`baselines.common.memory.retain_freed_memory`) unless ``--no-retain-memory``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import time

import numpy as np
import torch

import depp_envs
from baselines.algos import QMIX
from baselines.common.buffers import EpisodeData
from baselines.common.memory import retain_freed_memory


def training_throughput(env_id: str, iterations: int, seed: int = 0) -> dict:
    env = depp_envs.make_batched(env_id, 8, copy_outputs=False)
    model = QMIX.from_preset("qmix", env=env, seed=seed)
    model.learn(1)  # sets up logger and collector
    model._setup_learn(0, None, reset_num_timesteps=False)
    callback = model._init_callback(None)
    while len(model.replay_buffer) < model.batch_size:  # warm-up: fill to one batch
        model._collect_and_store(callback)
    collect_s = train_s = 0.0
    steps0 = model.num_timesteps
    for _ in range(iterations):
        t0 = time.perf_counter()
        model._collect_and_store(callback)
        t1 = time.perf_counter()
        model._train_iteration()
        t2 = time.perf_counter()
        collect_s += t1 - t0
        train_s += t2 - t1
    steps = model.num_timesteps - steps0
    return {
        "env": env_id,
        "env_steps": steps,
        "iterations": iterations,
        "env_steps_per_s": steps / (collect_s + train_s),
        "collection_share": collect_s / (collect_s + train_s),
        "collect_s_per_iteration": collect_s / iterations,
        "train_s_per_iteration": train_s / iterations,
        "collection_only_env_steps_per_s": steps / collect_s,
        "mean_episode_length": steps / max(1, iterations * 8),
    }


def collection_throughput(env_id: str, iterations: int, rounds: int = 5, seed: int = 0, compare_acting: bool = False) -> dict:
    """Env-steps/s of collection alone (8 episodes per iteration, the ``qmix`` preset's ε-greedy agents).

    ``compare_acting``: each round also collects with the policy's torch acting path
    (``compiled_acting = False``) right after the compiled one, and reports both and their ratio.
    """
    env = depp_envs.make_batched(env_id, 8, copy_outputs=False)
    model = QMIX.from_preset("qmix", env=env, seed=seed)
    model.learn(1)
    model._setup_learn(0, None, reset_num_timesteps=False)
    callback = model._init_callback(None)
    for _ in range(5):  # warm-up
        model._collect_and_store(callback)

    def rate() -> float:
        t0, steps0 = time.perf_counter(), model.num_timesteps
        for _ in range(iterations):
            model._collect_and_store(callback)
        return (model.num_timesteps - steps0) / (time.perf_counter() - t0)

    rates, torch_rates = [], []
    for _ in range(rounds):
        model.policy.compiled_acting = True
        rates.append(rate())
        if compare_acting:
            model.policy.compiled_acting = False
            torch_rates.append(rate())
    model.policy.compiled_acting = True
    rounded = [round(r) for r in rates]
    out = {"env": env_id, "iterations_per_round": iterations, "env_steps_per_s_rounds": rounded, "best": max(rounded)}
    if compare_acting:
        out["torch_acting_env_steps_per_s_rounds"] = [round(r) for r in torch_rates]
        out["compiled_over_torch_acting_per_round"] = [round(a / b, 2) for a, b in zip(rates, torch_rates)]
    return out


def fixed_batch_step(env_id: str, seed: int = 0):
    """``(model.train, batch)``: the ``qmix`` preset's ``train()`` on one fixed batch of 128 episodes collected from ``env_id``."""
    env = depp_envs.make_batched(env_id, 8, copy_outputs=False)
    model = QMIX.from_preset("qmix", env=env, seed=seed)
    model.learn(1)
    model._setup_learn(0, None, reset_num_timesteps=False)
    callback = model._init_callback(None)
    while len(model.replay_buffer) < 2 * model.batch_size:
        model._collect_and_store(callback)
    batch = model.replay_buffer.sample(model.batch_size)
    model.replay_buffer.sample = lambda k, b=batch: b
    model.policy.set_training_mode(True)
    return model.train, batch


def env_batch_step_time(env_id: str, rounds: int = 5, repeats: int = 6, seed: int = 0) -> dict:
    """``train()`` on one fixed batch of 128 episodes collected from ``env_id`` (real lengths and padding).

    Also the minor page faults and the kernel (system) time per call, over the timed calls.
    """
    train, batch = fixed_batch_step(env_id, seed)
    for _ in range(3):
        train()
    medians = []
    before = resource.getrusage(resource.RUSAGE_SELF)
    for _ in range(rounds):
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            train()
            times.append(time.perf_counter() - t0)
        medians.append(round(1000 * statistics.median(times), 1))
    after = resource.getrusage(resource.RUSAGE_SELF)
    calls = rounds * repeats
    return {
        "env": env_id,
        "mean_length": float(batch.lengths.float().mean()),
        "train_ms_round_medians": medians,
        "page_faults_per_step": round((after.ru_minflt - before.ru_minflt) / calls),
        "kernel_ms_per_step": round(1000 * (after.ru_stime - before.ru_stime) / calls, 2),
    }


def our_gradient_step(seed: int = 0):
    """``model.train()`` of the ``qmix`` preset on a fixed batch of 128 full 50-step episodes with 2 agents."""
    env = depp_envs.make_batched("depp/DiscretePP-v0", 8, n_agents=2, episode_limit=50)
    model = QMIX.from_preset("qmix", env=env, seed=seed)
    N, O, S, A, T = model.n_agents, model.obs_dim, model.state_dim, model.n_actions, 50
    rng = np.random.default_rng(seed)
    E = 128
    data = EpisodeData(
        rng.integers(0, 2, (E, T + 1, N, O)).astype(np.float32),
        rng.integers(0, 2, (E, T + 1, S)).astype(np.float32),
        np.ones((E, T + 1, N, A), bool),
        rng.integers(0, A, (E, T + 1, N)),
        rng.random((E, T)),
        np.full(E, T),
        np.zeros(E, bool),
        np.ones(E, bool),
    )
    model.replay_buffer.add(data)
    model.learn(1)  # logger
    model.policy.set_training_mode(True)
    t0 = time.perf_counter()
    batch = model.replay_buffer.sample(128)
    sample_ms = 1000 * (time.perf_counter() - t0)
    model.replay_buffer.sample = lambda k, b=batch: b
    return model.train, {"batch": f"{E} episodes x {T + 1} indices x {N} agents", "sample_ms": sample_ms}


def alternate(steps: dict, rounds: int, repeats: int) -> dict:
    """Time each step function ``repeats`` times per round, the functions taking turns over ``rounds`` rounds.

    Per function: the median over all calls and the median of the per-round medians; per round,
    the ratio of each function's median to the first's, whose median is the comparable figure on
    a shared machine (slow phases of other jobs hit both sides of a round alike).
    """
    for step in steps.values():  # warm-up (allocations, compilation)
        for _ in range(3):
            step()
    calls = {name: [] for name in steps}
    round_medians = {name: [] for name in steps}
    for _ in range(rounds):
        for name, step in steps.items():
            times = []
            for _ in range(repeats):
                t0 = time.perf_counter()
                step()
                times.append(time.perf_counter() - t0)
            calls[name] += times
            round_medians[name].append(statistics.median(times))
    first = next(iter(steps))
    out = {}
    for name in steps:
        out[name] = {
            "ms_median": 1000 * statistics.median(calls[name]),
            "ms_min": 1000 * min(calls[name]),
            "ms_round_medians": [round(1000 * m, 1) for m in round_medians[name]],
        }
        if name != first:
            ratios = [b / a for a, b in zip(round_medians[first], round_medians[name])]
            out[name][f"over_{first}_per_round"] = [round(r, 2) for r in ratios]
            out[name][f"over_{first}_median"] = statistics.median(ratios)
    return out


class _ReferenceAgent(torch.nn.Module):
    """fc1 -> ReLU -> GRUCell -> fc2, stepped once per time index."""

    def __init__(self, input_dim: int, hidden: int, n_actions: int) -> None:
        super().__init__()
        self.fc1 = torch.nn.Linear(input_dim, hidden)
        self.rnn = torch.nn.GRUCell(hidden, hidden)
        self.fc2 = torch.nn.Linear(hidden, n_actions)

    def forward(self, x: torch.Tensor, h: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        h = self.rnn(torch.relu(self.fc1(x)), h)
        return self.fc2(h), h


class _ReferenceMixer(torch.nn.Module):
    """The QMIX mixer with two-layer hypernetworks for the first and final weights, mixed by bmm."""

    def __init__(self, n_agents: int, state_dim: int, embed: int = 32, hyper: int = 64) -> None:
        super().__init__()
        nn = torch.nn
        self.n_agents, self.embed = n_agents, embed
        self.hyper_w_1 = nn.Sequential(nn.Linear(state_dim, hyper), nn.ReLU(), nn.Linear(hyper, embed * n_agents))
        self.hyper_w_final = nn.Sequential(nn.Linear(state_dim, hyper), nn.ReLU(), nn.Linear(hyper, embed))
        self.hyper_b_1 = nn.Linear(state_dim, embed)
        self.V = nn.Sequential(nn.Linear(state_dim, embed), nn.ReLU(), nn.Linear(embed, 1))

    def forward(self, qs: torch.Tensor, states: torch.Tensor) -> torch.Tensor:
        E, T = qs.shape[0], qs.shape[1]
        s = states.reshape(-1, states.shape[-1])
        q = qs.reshape(-1, 1, self.n_agents)
        w1 = torch.abs(self.hyper_w_1(s)).view(-1, self.n_agents, self.embed)
        hidden = torch.nn.functional.elu(torch.bmm(q, w1) + self.hyper_b_1(s).view(-1, 1, self.embed))
        w_final = torch.abs(self.hyper_w_final(s)).view(-1, self.embed, 1)
        return (torch.bmm(hidden, w_final) + self.V(s).view(-1, 1, 1)).view(E, T, 1)


def reference_gradient_step(seed: int = 0):
    """The plain (epymarl-structured) QMIX gradient step on 128 x 51 x 2 agents, as a function."""
    import copy

    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    E, T, N, O, S, A, H = 128, 50, 2, 75, 300, 6, 64  # the same shapes as gradient_step_time
    gamma, lam = 0.99, 0.6
    agent = _ReferenceAgent(O + A + N, H, A)
    mixer = _ReferenceMixer(N, S)
    target_agent, target_mixer = copy.deepcopy(agent), copy.deepcopy(mixer)
    params = list(agent.parameters()) + list(mixer.parameters())
    optimiser = torch.optim.Adam(params, lr=1e-3)
    obs = torch.as_tensor(rng.integers(0, 2, (E, T + 1, N, O)), dtype=torch.float32)
    state = torch.as_tensor(rng.integers(0, 2, (E, T + 1, S)), dtype=torch.float32)
    actions = torch.as_tensor(rng.integers(0, A, (E, T + 1, N)))
    avail = torch.ones(E, T + 1, N, A)
    reward = torch.as_tensor(rng.random((E, T)), dtype=torch.float32).unsqueeze(-1)
    terminated = torch.zeros(E, T, 1)
    terminated[:, -1] = 1.0
    mask = torch.ones(E, T, 1)
    onehot = torch.nn.functional.one_hot(actions, A).float()
    last_action = torch.cat([torch.zeros_like(onehot[:, :1]), onehot[:, :-1]], dim=1)
    ids = torch.eye(N).expand(E, N, N)

    def unroll(net: _ReferenceAgent) -> torch.Tensor:
        h = torch.zeros(E * N, H)
        out = []
        for t in range(T + 1):  # agent inputs built per step, as a multi-agent controller does
            x = torch.cat([obs[:, t], last_action[:, t], ids], dim=-1).reshape(E * N, -1)
            q, h = net(x, h)
            out.append(q.view(E, N, A))
        return torch.stack(out, dim=1)

    def step() -> None:
        qs = unroll(agent)
        chosen = torch.gather(qs[:, :-1], 3, actions[:, :-1].unsqueeze(-1)).squeeze(-1)
        with torch.no_grad():
            target_qs = unroll(target_agent)
            greedy = qs.detach().masked_fill(avail == 0, -1e10).argmax(dim=3, keepdim=True)
            target_max = torch.gather(target_qs, 3, greedy).squeeze(-1)
            target_tot = target_mixer(target_max, state)
            returns = torch.zeros(E, T + 1, 1)
            returns[:, -1] = target_tot[:, -1] * (1 - terminated.sum(dim=1))
            for t in range(T - 1, -1, -1):
                returns[:, t] = lam * gamma * returns[:, t + 1] + mask[:, t] * (
                    reward[:, t] + (1 - lam) * gamma * target_tot[:, t + 1] * (1 - terminated[:, t])
                )
            targets = returns[:, :-1]
        q_tot = mixer(chosen, state[:, :-1])
        td = (q_tot - targets) * mask
        loss = (td**2).sum() / mask.sum()
        optimiser.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(params, 10.0)
        optimiser.step()

    return step


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="depp/Battle-3m-v0")
    parser.add_argument("--iterations", type=int, default=40)
    parser.add_argument("--grad-rounds", type=int, default=6, help="rounds of the alternated gradient-step timing")
    parser.add_argument("--grad-repeats", type=int, default=5, help="calls per side and round")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--skip-training", action="store_true", help="time only the two gradient steps")
    parser.add_argument("--collection-only", action="store_true", help="time only collection (5 rounds of --iterations)")
    parser.add_argument("--env-batch-step", action="store_true", help="time only train() on a fixed batch collected from --env")
    parser.add_argument("--no-retain-memory", action="store_true", help="glibc's default malloc (as depp train --no-retain-memory)")
    parser.add_argument(
        "--compare-acting", action="store_true", help="with --collection-only: alternate the compiled and the torch acting path"
    )
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    retained = False if args.no_retain_memory else retain_freed_memory()
    load_before = os.getloadavg()[0]
    if args.env_batch_step:
        out = {
            "env_batch_step": env_batch_step_time(args.env),
            "retain_freed_memory": retained,
            "load_average_1min": [load_before, os.getloadavg()[0]],
        }
        print(json.dumps(out, indent=1))
        return
    if args.collection_only:
        collection = collection_throughput(args.env, args.iterations, compare_acting=args.compare_acting)
        out = {"collection": collection, "load_average_1min": [load_before, os.getloadavg()[0]]}
        print(json.dumps(out, indent=1))
        return
    out = {
        "machine": f"{platform.processor() or platform.machine()}, {torch.get_num_threads()} torch thread(s), torch {torch.__version__}",
        "retain_freed_memory": retained,
        "training": None if args.skip_training else training_throughput(args.env, args.iterations),
    }
    ours, info = our_gradient_step()
    timing = alternate({"ours": ours, "reference": reference_gradient_step()}, args.grad_rounds, args.grad_repeats)
    out["gradient_step"] = {**info, **timing}
    out["reference_over_ours"] = timing["reference"]["over_ours_median"]
    out["load_average_1min"] = {"start": load_before, "end": os.getloadavg()[0], "cpus": os.cpu_count()}
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
