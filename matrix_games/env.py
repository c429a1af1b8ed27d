"""The one-step cooperative matrix game as a :class:`BatchedMultiAgentEnv`.

Matches pymarl2's one-step game (docs/reference/algorithms.md §10): every agent observes the one-hot step
counter (``[1, 0]`` before the step, ``[0, 1]`` after), the state is the same vector, every
action is available, and the episode terminates after one step with reward ``payoff[a_0, a_1, ...]``.
Tables whose agents have different action counts are padded to the largest count; padded
actions are unavailable (executed as action 0 with ``invalid_action="noop"``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from depp_envs.core.batched import BatchedMultiAgentEnv, resolve_episode_limit
from matrix_games.payoffs import as_payoff_table, optimal_joint_actions


class MatrixGame(BatchedMultiAgentEnv):
    """B copies of a one-step matrix game.

    Args:
        payoff: a name (``"nonmonotonic"``, ``"nonmonotonic_shaped"`` / ``"reshaped"``,
            ``"nonmonotonic_mild"`` / ``"pymarl2"``, ``"climbing"``, ``"penalty"``) or a nested list /
            array with one axis per agent (2 to 4 agents).
        k: the penalty game's miscoordination payoff (``payoff="penalty"`` only, default -100).
        num_envs, invalid_action, autoreset, copy_outputs, render_mode: see ``BatchedMultiAgentEnv``.
        episode_limit / max_cycles: accepted for API symmetry (a positive int); the game
            terminates after its one step whatever the limit.
    """

    metadata = {"name": "matrix_game_v0", "render_modes": ["human", "rgb_array"], "render_fps": 2}
    env_name = "matrix_game"

    def __init__(
        self,
        payoff: str | list | np.ndarray | None = "nonmonotonic",
        *,
        k: float | None = None,
        num_envs: int = 1,
        episode_limit: int | None = None,
        max_cycles: int | None = None,
        invalid_action: str = "raise",
        autoreset: bool = True,
        copy_outputs: bool = True,
        render_mode: str | None = None,
    ) -> None:
        limit = resolve_episode_limit(episode_limit, max_cycles, default=1, where=self.env_name)
        if payoff is None:
            raise ValueError("matrix_game: payoff is required (matrix_games/Custom-v0): pass payoff=[[...], ...], one axis per agent")
        self.payoff_table = as_payoff_table(payoff, k=k)
        self.payoff_table.flags.writeable = False
        self.optimal_joint_actions = optimal_joint_actions(self.payoff_table)
        self.optimal_value = float(self.payoff_table.max())
        self.action_counts = tuple(int(n) for n in self.payoff_table.shape)
        n_agents = self.payoff_table.ndim
        n_actions = max(self.action_counts)
        box = spaces.Box(0.0, 1.0, (2,), np.float32)
        super().__init__(
            num_envs=num_envs,
            possible_agents=[f"agent_{i}" for i in range(n_agents)],
            observation_space=box,
            action_space=spaces.Discrete(n_actions),
            state_space=spaces.Box(0.0, 1.0, (2,), np.float32),
            episode_limit=limit,
            invalid_action=invalid_action,
            autoreset=autoreset,
            copy_outputs=copy_outputs,
            render_mode=render_mode,
        )
        self._valid = np.zeros((n_agents, n_actions), dtype=bool)
        for i, count in enumerate(self.action_counts):
            self._valid[i, :count] = True
        self._done = np.zeros(self.num_envs, dtype=bool)
        self.last_actions = np.full((self.num_envs, n_agents), -1, dtype=np.int64)

    def _reset_copies(self, copies: np.ndarray, options: dict[str, Any] | None) -> None:
        self._done[copies] = False
        self.last_actions[copies] = -1

    def _step_copies(self, actions: np.ndarray, invalid: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict]:
        reward = self.payoff_table[tuple(actions.T)]
        self.last_actions[:] = actions
        self._done[:] = True
        return reward, np.ones(self.num_envs, dtype=bool), {}

    def _write_observations(self, copies: np.ndarray | None) -> None:
        sel = slice(None) if copies is None else copies
        done = self._done[sel].astype(np.float32)
        self._obs[sel, :, 0] = (1.0 - done)[:, None]
        self._obs[sel, :, 1] = done[:, None]
        self._state[sel, 0] = 1.0 - done
        self._state[sel, 1] = done
        self._avail[sel] = self._valid
        self._alive[sel] = True

    def _fallback_actions(self) -> np.ndarray:
        return np.zeros((self.num_envs, self.n_agents), dtype=np.int64)

    def render_rgb(self, env_index: int = 0) -> np.ndarray:
        """The payoff table (2-agent games), the optimum framed green and the last joint action filled."""
        from depp_envs.core.render import canvas_to_rgb, draw_text, new_canvas

        table = self.payoff_table
        if table.ndim != 2:
            table = table.reshape(table.shape[0], -1)
        rows, cols = table.shape
        cell = 64
        canvas = new_canvas(cols * cell, rows * cell)
        pygame = __import__("pygame")
        last = self.last_actions[env_index]
        for r in range(rows):
            for c in range(cols):
                rect = pygame.Rect(c * cell, r * cell, cell, cell)
                if self.payoff_table.ndim == 2 and last[0] == r and last[1] == c:
                    pygame.draw.rect(canvas, (255, 220, 120), rect)
                if table[r, c] == self.optimal_value:
                    pygame.draw.rect(canvas, (40, 160, 60), rect, 4)
                pygame.draw.rect(canvas, (0, 0, 0), rect, 1)
                draw_text(canvas, f"{table[r, c]:g}", rect.center, size=22)
        return canvas_to_rgb(canvas)
