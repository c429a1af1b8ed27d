"""Vectorised episode collector over a :class:`BatchedMultiAgentEnv` (docs/reference/algorithms.md §6).

All ``B`` copies step together, one joint vector step at a time, with one batched forward pass of
the shared agent network. Each copy writes its running episode into a padded staging slot; when a
copy's episode ends (same-step auto-reset), the collector:

1. writes the final observation, state and available actions (``info["final_*"]``) at index ``L``;
2. chooses the behaviour action ``u_L`` at that final observation (stored, never executed);
3. hands the finished episode out and restarts the slot with the reset observation.

``collect(n)`` steps until ``n`` episodes have finished. When all copies end together (matrix
games, fixed-length tasks) this is exactly pymarl2's iteration of ``batch_size_run`` episodes;
with variable lengths a copy that finishes early starts its next episode at once instead of
idling (the next iteration continues it).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import torch

from baselines.common.buffers import EpisodeData
from depp_envs.core.batched import BatchedMultiAgentEnv

#: ``step_hook(new_obs, rewards, dones, infos, actions) -> bool`` (False stops collection)
StepHook = Callable[[np.ndarray, np.ndarray, np.ndarray, dict, np.ndarray], bool]


def no_last_actions(env: BatchedMultiAgentEnv, rows: int) -> np.ndarray:
    """The "no previous action" input of ``rows`` copies: ``[rows, N]`` of −1, or ``[rows, N, d]`` zeros for continuous actions."""
    if env.discrete:
        return np.full((rows, env.n_agents), -1, dtype=np.int64)
    return np.zeros((rows, env.n_agents, *env.action_space.shape), dtype=np.float32)


class EpisodeCollector:
    """Collects whole episodes from ``env`` with ``policy.act`` (see ``ValueMixingPolicy.act``).

    Args:
        env: the batched env (its ``num_envs`` copies all run).
        policy: exposes ``act(obs, last_actions, avail, hidden, epsilon, deterministic)`` and ``init_hidden(rows)``.
    """

    def __init__(self, env: BatchedMultiAgentEnv, policy: Any) -> None:
        self.env = env
        self.policy = policy
        B, N, T = env.num_envs, env.n_agents, env.episode_limit
        self.B, self.N, self.T = B, N, T
        self.discrete = env.discrete
        A = env.n_actions
        self.obs = np.zeros((B, T + 1, N, env.obs_dim), dtype=np.float32)
        self.state = np.zeros((B, T + 1, env.state_dim), dtype=np.float32)
        self.avail = np.zeros((B, T + 1, N, A), dtype=bool)
        if self.discrete:
            self.actions = np.zeros((B, T + 1, N), dtype=np.int64)
        else:
            self.actions = np.zeros((B, T + 1, N, *env.action_space.shape), dtype=np.float32)
        self.reward = np.zeros((B, T), dtype=np.float64)
        self.t = np.zeros(B, dtype=np.int64)
        self.rows = np.arange(B)
        self.started = False
        self.hidden: torch.Tensor | None = None
        self.last_actions = no_last_actions(env, B)
        self.cur_obs = np.zeros((B, N, env.obs_dim), dtype=np.float32)
        self.cur_avail = np.zeros((B, N, A), dtype=bool)

    def reset(self, seed: int | None = None) -> None:
        """Reset every copy (copy j gets ``seed + j``) and clear the staging slots."""
        step = self.env.reset(seed=seed)
        self.t[:] = 0
        self.last_actions[:] = no_last_actions(self.env, 1)
        self.hidden = self.policy.init_hidden(self.B * self.N)
        self._receive(step.obs, step.state, step.avail_actions)
        self.started = True

    def _receive(self, obs: np.ndarray, state: np.ndarray, avail: np.ndarray) -> None:
        rows, t = self.rows, self.t
        self.obs[rows, t] = obs
        self.state[rows, t] = state
        self.avail[rows, t] = avail
        np.copyto(self.cur_obs, obs)
        np.copyto(self.cur_avail, avail)

    def collect(
        self,
        n_episodes: int,
        epsilon: Callable[[], float],
        step_hook: StepHook | None = None,
        deterministic: bool = False,
    ) -> tuple[EpisodeData, list[dict[str, float]], bool]:
        """Step all copies until ``n_episodes`` episodes finished.

        Returns ``(episodes, infos, continue_training)``: the finished episodes, one
        ``{"r", "l", "won"?}`` dict per episode, and False if ``step_hook`` asked to stop.
        """
        if not self.started:
            self.reset()
        env, policy = self.env, self.policy
        finished: list[tuple] = []
        infos: list[dict[str, float]] = []
        keep_going = True
        N = self.N
        while len(finished) < n_episodes:
            eps = float(epsilon())
            actions, self.hidden = policy.act(self.cur_obs, self.last_actions, self.cur_avail, self.hidden, eps, deterministic)
            rows, t = self.rows, self.t
            self.actions[rows, t] = actions
            step = env.step(actions)
            self.reward[rows, t] = step.reward
            self.t += 1
            done = step.terminated | step.truncated
            if done.any():
                ended = np.flatnonzero(done)
                info = step.info
                te = self.t[ended]
                final_obs = info["final_obs"][ended]
                final_avail = info["final_avail_actions"][ended]
                self.obs[ended, te] = final_obs
                self.state[ended, te] = info["final_state"][ended]
                self.avail[ended, te] = final_avail
                # u_L: the behaviour action at the final observation (never executed)
                row_idx = torch.as_tensor((ended[:, None] * N + np.arange(N)).reshape(-1), device=self.hidden.device)
                final_actions, _ = policy.act(final_obs, actions[ended], final_avail, self.hidden[row_idx], eps, deterministic)
                self.actions[ended, te] = final_actions
                won = info.get("battle_won")
                for k, b in enumerate(ended.tolist()):
                    L = int(te[k])
                    finished.append(
                        (
                            self.obs[b, : L + 1].copy(),
                            self.state[b, : L + 1].copy(),
                            self.avail[b, : L + 1].copy(),
                            self.actions[b, : L + 1].copy(),
                            self.reward[b, :L].copy(),
                            L,
                            bool(step.terminated[b]),
                            bool(step.truncated[b]),
                        )
                    )
                    entry = {"r": float(info["episode_return"][b]), "l": float(info["episode_length"][b])}
                    if won is not None:
                        entry["won"] = float(won[b])
                    infos.append(entry)
                self.t[ended] = 0
                hidden = self.hidden.view(self.B, N, -1)
                hidden[torch.as_tensor(ended, device=hidden.device)] = 0.0
                self.last_actions[:] = actions
                self.last_actions[ended] = no_last_actions(env, 1)
                self.reward[ended] = 0.0
            else:
                self.last_actions[:] = actions
            self._receive(step.obs, step.state, step.avail_actions)
            if step_hook is not None and not step_hook(step.obs, step.reward, done, step.info, actions):
                keep_going = False
                break
        return self._stack(finished), infos, keep_going

    def _stack(self, finished: list[tuple]) -> EpisodeData:
        E = len(finished)
        Tm = max((f[5] for f in finished), default=0)
        env = self.env
        obs = np.zeros((E, Tm + 1, self.N, env.obs_dim), dtype=np.float32)
        state = np.zeros((E, Tm + 1, env.state_dim), dtype=np.float32)
        avail = np.zeros((E, Tm + 1, self.N, env.n_actions), dtype=bool)
        actions = np.zeros((E, Tm + 1, *self.actions.shape[2:]), dtype=self.actions.dtype)
        reward = np.zeros((E, Tm), dtype=np.float64)
        lengths = np.zeros(E, dtype=np.int64)
        terminated = np.zeros(E, dtype=bool)
        truncated = np.zeros(E, dtype=bool)
        for k, (o, s, av, a, r, L, te, tr) in enumerate(finished):
            obs[k, : L + 1], state[k, : L + 1], avail[k, : L + 1], actions[k, : L + 1] = o, s, av, a
            reward[k, :L] = r
            lengths[k], terminated[k], truncated[k] = L, te, tr
        return EpisodeData(obs, state, avail, actions, reward, lengths, terminated, truncated)
