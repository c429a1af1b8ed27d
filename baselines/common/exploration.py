"""Exploration: the linear ε schedule and masked ε-greedy selection (docs/reference/algorithms.md §2.3, §2.4)."""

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


# ------------------------------------------------------------------------------ stochastic policies (LICA, RIIT, VMIX, DOP)
#: logit of unavailable actions before a softmax (``mask_before_softmax``, docs/reference/algorithms.md §2.3)
MASKED_LOGIT = -1e5


def masked_softmax(logits: torch.Tensor, avail: torch.Tensor) -> torch.Tensor:
    """``softmax`` over the last axis with unavailable logits set to −1e5, unavailable probabilities then exactly 0."""
    probs = torch.softmax(logits.masked_fill(~avail, MASKED_LOGIT), dim=-1)
    return probs.masked_fill(~avail, 0.0)


def epsilon_mixed_probs(probs: torch.Tensor, avail: torch.Tensor, epsilon: float) -> torch.Tensor:
    """``(1 - ε) π̃ + ε Uniform(avail)``, with ``π̃`` = ``probs`` zeroed on unavailable actions and renormalised."""
    avail_f = avail.to(probs.dtype)
    masked = probs * avail_f
    masked = masked / masked.sum(-1, keepdim=True).clamp(min=1e-12)
    uniform = avail_f / avail_f.sum(-1, keepdim=True).clamp(min=1.0)
    return (1.0 - epsilon) * masked + epsilon * uniform


def gumbel_max_sample(logits: torch.Tensor, avail: torch.Tensor, generator: torch.Generator | None = None) -> torch.Tensor:
    """One draw per row from ``masked_softmax(logits, avail)`` by the Gumbel-max trick (unavailable never drawn)."""
    u = torch.rand(logits.shape, generator=generator, device=logits.device).clamp_(1e-20, 1.0 - 1e-7)
    gumbel = -torch.log(-torch.log(u))
    return (logits + gumbel).masked_fill(~avail, MASKED_VALUE).argmax(dim=-1)


def gumbel_softmax(
    logits: torch.Tensor, avail: torch.Tensor | None = None, tau: float = 1.0, hard: bool = False, generator: torch.Generator | None = None
) -> torch.Tensor:
    """Differentiable relaxed one-hot sample ``softmax((logits + g) / τ)``, g ~ Gumbel(0, 1).

    With ``hard=True`` the forward value is the one-hot of the argmax and the gradient that of the
    relaxed sample (straight-through). Unavailable actions get probability 0.
    """
    if tau <= 0:
        raise ValueError(f"tau must be > 0, got {tau}")
    u = torch.rand(logits.shape, generator=generator, device=logits.device).clamp_(1e-20, 1.0 - 1e-7)
    z = (logits - torch.log(-torch.log(u))) / tau
    if avail is not None:
        z = z.masked_fill(~avail, MASKED_LOGIT)
    soft = torch.softmax(z, dim=-1)
    if avail is not None:
        soft = soft.masked_fill(~avail, 0.0)
    if not hard:
        return soft
    onehot = torch.zeros_like(soft).scatter_(-1, soft.argmax(-1, keepdim=True), 1.0)
    return onehot + soft - soft.detach()


def categorical_entropy(probs: torch.Tensor) -> torch.Tensor:
    """``H(π) = -Σ_a π(a) log π(a)`` over the last axis (zero-probability actions contribute 0, never NaN)."""
    logp = torch.log(probs.clamp(min=1e-12))
    return -(torch.where(probs > 0, probs * logp, torch.zeros_like(probs))).sum(-1)


def adaptive_entropy_loss(entropy: torch.Tensor, coef: float) -> torch.Tensor:
    """Adaptive entropy (docs/reference/algorithms.md §5.11): ``L_ent = -c · H / sg(H)``, gradient ``-c ∇H / H = -c ∇ log H``.

    ``entropy`` is the scalar (masked mean) entropy ``H``; its value is ``-c``.
    """
    return -coef * entropy / entropy.detach().clamp(min=1e-12)
