"""A tiny task for testing the batched contract itself (not shipped in the package).

Two agents, three actions. Agent 1 may never play action 2 (unavailable). Each copy draws a
start value ``u`` at reset from its reset stream and, each step, a draw ``d`` from its dynamics
stream; the episode terminates when ``d < p_end``. Agent 1 dies (``agent_alive`` False, zero
observation, only action 0 available) once ``kill_agent_at`` steps have passed.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from depp_envs.core.batched import BatchedMultiAgentEnv, resolve_episode_limit


class ToyTask(BatchedMultiAgentEnv):
    env_name = "toy_task"
    metadata = {"name": "toy_task_v0", "render_modes": ["human", "rgb_array"], "render_fps": 10}

    def __init__(self, num_envs=1, episode_limit=None, max_cycles=None, p_end=0.2, kill_agent_at=None, **kwargs):
        super().__init__(
            num_envs=num_envs,
            possible_agents=["agent_0", "agent_1"],
            observation_space=spaces.Box(-10.0, 10.0, (3,), np.float32),
            action_space=spaces.Discrete(3),
            state_space=spaces.Box(-100.0, 100.0, (2,), np.float32),
            episode_limit=resolve_episode_limit(episode_limit, max_cycles, default=5),
            **kwargs,
        )
        self.p_end = p_end
        self.kill_agent_at = kill_agent_at
        self.u = np.zeros(self.num_envs)
        self.t = np.zeros(self.num_envs, dtype=np.int64)
        self.last_draw = np.zeros(self.num_envs)
        self.executed = np.zeros((self.num_envs, 2), dtype=np.int64)

    def _reset_copies(self, copies, options):
        self.u[copies] = self.reset_random.uniform_for(copies, 1)[:, 0]
        self.t[copies] = 0

    def _step_copies(self, actions, invalid):
        d = self.random.uniform(1)[:, 0]
        self.last_draw[:] = d
        self.executed[:] = actions
        self.t += 1
        reward = actions.sum(axis=1) + self.u
        terminated = d < self.p_end
        return reward, terminated, {"draw": d.copy()}

    def _write_observations(self, copies):
        sel = slice(None) if copies is None else copies
        t = self.t[sel].astype(np.float32)
        u = self.u[sel].astype(np.float32)
        self._obs[sel, :, 0] = t[:, None]
        self._obs[sel, :, 1] = u[:, None]
        self._obs[sel, :, 2] = np.array([0.0, 1.0], dtype=np.float32)
        self._state[sel, 0] = t
        self._state[sel, 1] = u
        self._avail[sel] = True
        self._avail[sel, 1, 2] = False
        self._alive[sel] = True
        if self.kill_agent_at is not None:
            dead = self.t[sel] >= self.kill_agent_at
            alive = self._alive[sel]
            alive[:, 1] = ~dead
            self._alive[sel] = alive
            obs = self._obs[sel]
            obs[dead, 1] = 0.0
            self._obs[sel] = obs
            avail = self._avail[sel]
            avail[dead, 1] = [True, False, False]
            self._avail[sel] = avail

    def _fallback_actions(self):
        return np.zeros((self.num_envs, self.n_agents), dtype=np.int64)

    def render_rgb(self, env_index=0):
        frame = np.zeros((8, 8, 3), dtype=np.uint8)
        frame[..., 0] = int(255 * self.u[env_index])
        return frame
