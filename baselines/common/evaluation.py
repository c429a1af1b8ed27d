"""Greedy test episodes: mean return, length and win rate (docs/reference/algorithms.md §6)."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from stable_baselines3.common.callbacks import BaseCallback

from baselines.common.rollout import no_last_actions
from depp_envs.core.batched import BatchedMultiAgentEnv


def run_episodes(
    policy: Any, env: BatchedMultiAgentEnv, n_episodes: int, deterministic: bool = True, epsilon: float = 0.0, seed: int | None = None
) -> dict[str, np.ndarray]:
    """Run ``n_episodes`` episodes on the copies of ``env`` (copy j runs its share) and return per-episode arrays.

    Returns ``{"returns", "lengths", "won"}`` (``won`` is empty when the env reports no ``battle_won``).
    """
    if n_episodes < 1:
        raise ValueError(f"n_eval_episodes must be >= 1, got {n_episodes}")
    B, N = env.num_envs, env.n_agents
    targets = np.array([(n_episodes + B - 1 - j) // B for j in range(B)])
    counts = np.zeros(B, dtype=np.int64)
    returns: list[float] = []
    lengths: list[float] = []
    won: list[float] = []
    step = env.reset(seed=seed)
    hidden = policy.init_hidden(B * N)
    last = no_last_actions(env, B)
    obs, avail = step.obs.copy(), step.avail_actions.copy()
    while np.any(counts < targets):
        actions, hidden = policy.act(obs, last, avail, hidden, epsilon, deterministic)
        step = env.step(actions)
        done = step.terminated | step.truncated
        last = actions.copy()
        if done.any():
            ended = np.flatnonzero(done)
            flag = step.info.get("battle_won")
            for b in ended.tolist():
                if counts[b] < targets[b]:
                    returns.append(float(step.info["episode_return"][b]))
                    lengths.append(float(step.info["episode_length"][b]))
                    if flag is not None:
                        won.append(float(flag[b]))
                    counts[b] += 1
            hidden.view(B, N, -1)[torch.as_tensor(ended, device=hidden.device)] = 0.0
            last[ended] = no_last_actions(env, 1)
        obs, avail = step.obs.copy(), step.avail_actions.copy()
    return {"returns": np.asarray(returns), "lengths": np.asarray(lengths), "won": np.asarray(won)}


def evaluate_multiagent_policy(
    model: Any,
    env: Any,
    n_eval_episodes: int = 10,
    deterministic: bool = True,
    return_episode_rewards: bool = False,
) -> tuple[float, float] | tuple[list[float], list[int]]:
    """SB3's ``evaluate_policy`` for a multi-agent model on a batched env (or anything its ``_wrap_env`` accepts).

    Returns ``(mean_return, std_return)``, or ``(returns, lengths)`` with ``return_episode_rewards``.
    """
    batched = model._wrap_env(env, n_envs=1)
    result = run_episodes(
        model.policy, batched, n_eval_episodes, deterministic=deterministic, epsilon=0.0 if deterministic else model.exploration_rate
    )
    if return_episode_rewards:
        return result["returns"].tolist(), [int(x) for x in result["lengths"]]
    return float(result["returns"].mean()), float(result["returns"].std())


def evaluate(model: Any, env: Any, n_eval_episodes: int = 10, seed: int | None = None) -> dict[str, float]:
    """Greedy evaluation summary: ``mean_return``, ``std_return``, ``mean_length``, ``win_rate`` (NaN if undefined)."""
    batched = model._wrap_env(env, n_envs=1)
    result = run_episodes(model.policy, batched, n_eval_episodes, deterministic=True, seed=seed)
    return {
        "mean_return": float(result["returns"].mean()),
        "std_return": float(result["returns"].std()),
        "mean_length": float(result["lengths"].mean()),
        "win_rate": float(result["won"].mean()) if result["won"].size else float("nan"),
        "n_episodes": int(result["returns"].size),
    }


class MultiAgentEvalCallback(BaseCallback):
    """``EvalCallback`` for multi-agent models: every ``eval_freq`` ``on_step`` calls, run greedy episodes.

    Logs ``eval/mean_reward``, ``eval/mean_ep_length`` and ``eval/win_rate`` (when the env reports
    ``battle_won``); writes ``evaluations.npz`` to ``log_path`` and ``best_model.zip`` to
    ``best_model_save_path`` (atomically, via the model's ``save``).
    """

    def __init__(
        self,
        eval_env: Any,
        n_eval_episodes: int = 5,
        eval_freq: int = 10000,
        log_path: str | None = None,
        best_model_save_path: str | None = None,
        deterministic: bool = True,
        verbose: int = 1,
        seed: int | None = None,
    ) -> None:
        super().__init__(verbose=verbose)
        self.eval_env_spec = eval_env
        self.n_eval_episodes = int(n_eval_episodes)
        self.eval_freq = int(eval_freq)
        self.log_path = log_path
        self.best_model_save_path = best_model_save_path
        self.deterministic = deterministic
        self.eval_seed = seed
        self.best_mean_reward = -np.inf
        self.last_mean_reward = -np.inf
        self.evaluations_timesteps: list[int] = []
        self.evaluations_results: list[list[float]] = []
        self.evaluations_length: list[list[float]] = []
        self.evaluations_won: list[list[float]] = []
        self.eval_env: BatchedMultiAgentEnv | None = None

    def _init_callback(self) -> None:
        self.eval_env = self.model._wrap_env(self.eval_env_spec, n_envs=1, env_kwargs=getattr(self.model, "env_kwargs", None))
        self.model._check_compatible(self.eval_env)

    def evaluate_now(self) -> dict[str, float]:
        """Run the evaluation episodes, record and save; returns the summary."""
        result = run_episodes(self.model.policy, self.eval_env, self.n_eval_episodes, deterministic=self.deterministic, seed=self.eval_seed)
        self.model.policy.set_training_mode(False)
        mean_r, mean_l = float(result["returns"].mean()), float(result["lengths"].mean())
        self.evaluations_timesteps.append(self.num_timesteps)
        self.evaluations_results.append(result["returns"].tolist())
        self.evaluations_length.append(result["lengths"].tolist())
        self.evaluations_won.append(result["won"].tolist())
        self.logger.record("eval/mean_reward", mean_r)
        self.logger.record("eval/mean_ep_length", mean_l)
        summary = {
            "timesteps": self.num_timesteps,
            "mean_reward": mean_r,
            "std_reward": float(result["returns"].std()),
            "mean_ep_length": mean_l,
        }
        if result["won"].size:
            summary["win_rate"] = float(result["won"].mean())
            self.logger.record("eval/win_rate", summary["win_rate"])
        if self.verbose >= 1:
            extra = f", win rate {summary['win_rate']:.2f}" if "win_rate" in summary else ""
            print(f"Eval num_timesteps={self.num_timesteps}, episode_reward={mean_r:.2f} +/- {summary['std_reward']:.2f}{extra}")
        if self.log_path is not None:
            import os

            from baselines.common.files import save_npz_atomic

            save_npz_atomic(
                os.path.join(self.log_path, "evaluations.npz"),
                timesteps=np.asarray(self.evaluations_timesteps),
                results=np.asarray(self.evaluations_results),
                ep_lengths=np.asarray(self.evaluations_length),
            )
        self.last_mean_reward = mean_r
        if mean_r > self.best_mean_reward:
            self.best_mean_reward = mean_r
            if self.best_model_save_path is not None:
                import os

                self.model.save(os.path.join(self.best_model_save_path, "best_model.zip"))
        return summary

    def _on_step(self) -> bool:
        if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
            self.evaluate_now()
        return True
