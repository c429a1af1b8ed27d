"""Exploration: the linear ε schedule and masked ε-greedy selection (algorithms.md §2.3, §2.4)."""

from __future__ import annotations

import torch
from stable_baselines3.common.utils import LinearSchedule

#: fill value of unavailable actions before an argmax
MASKED_VALUE = -1e10


class EpsilonSchedule:
    """``ε(t) = max(ε_end, ε_start - (ε_start - ε_end) · t / anneal_steps)``, ``t`` = env steps collected.

    Built on SB3's :class:`~stable_baselines3.common.utils.LinearSchedule` (progress 1 -> 0 over
    ``anneal_steps``).
    """

    def __init__(self, start: float = 1.0, end: float = 0.05, anneal_steps: int = 100_000) -> None:
        if anneal_steps < 0:
            raise ValueError(f"exploration_steps must be >= 0, got {anneal_steps}")
        self.start, self.end, self.anneal_steps = float(start), float(end), int(anneal_steps)
        self._linear = LinearSchedule(self.start, self.end, 1.0)

    def __call__(self, t: int) -> float:
        if self.anneal_steps == 0:
            return self.end
        progress_remaining = 1.0 - min(float(t) / self.anneal_steps, 1.0)
        return float(self._linear(progress_remaining))

    def __repr__(self) -> str:
        return f"EpsilonSchedule(start={self.start}, end={self.end}, anneal_steps={self.anneal_steps})"


def masked_argmax(values: torch.Tensor, avail: torch.Tensor) -> torch.Tensor:
    """Argmax over the last axis among available actions (``avail`` bool, same shape)."""
    return values.masked_fill(~avail, MASKED_VALUE).argmax(dim=-1)


def epsilon_greedy(values: torch.Tensor, avail: torch.Tensor, epsilon: float, generator: torch.Generator | None = None) -> torch.Tensor:
    """Per row: with probability ε a uniformly random *available* action, else the available argmax.

    Args:
        values: ``[..., A]`` Q-values.
        avail: ``[..., A]`` bool available actions (each row has at least one).
        epsilon: exploration probability.
        generator: torch generator for the draws (None: the global torch stream).
    """
    greedy = masked_argmax(values, avail)
    if epsilon <= 0.0:
        return greedy
    scores = torch.rand(avail.shape, generator=generator, device=values.device)
    random_action = scores.masked_fill(~avail, -1.0).argmax(dim=-1)
    explore = torch.rand(greedy.shape, generator=generator, device=values.device) < epsilon
    return torch.where(explore, random_action, greedy)
