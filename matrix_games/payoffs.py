"""Named payoff tables of one-step cooperative matrix games (data, not code paths).

``table[a_0][a_1]...`` is the team reward when agent i plays ``a_i``; rows are ``agent_0``.
"""

from __future__ import annotations

from itertools import product

import numpy as np

from depp_envs.core.checks import check_real, holds_bool

#: Hu et al., Table 1: the non-monotonic game QMIX cannot represent.
NON_MONOTONIC = [[12.0, -12.0, -12.0], [-12.0, 0.0, 0.0], [-12.0, 0.0, 0.0]]
#: Hu et al.: the same game with -12 reshaped to -0.5 (their reward-shaping recommendation).
NON_MONOTONIC_SHAPED = [[12.0, -0.5, -0.5], [-0.5, 0.0, 0.0], [-0.5, 0.0, 0.0]]
#: the table shipped with pymarl2's one-step matrix game.
NON_MONOTONIC_MILD = [[12.0, -0.1, -0.1], [-0.1, 0.0, 0.0], [-0.1, 0.0, 0.0]]
#: the WQMIX paper's non-monotonic game (Rashid et al., 2020): the optimum 8 is below Hu et al.'s 12, so
#: under uniform play action 0's mean payoff (8 - 24) / 3 is below the others' -4 and monotonic mixers
#: settle on a 0 cell
NON_MONOTONIC_WQMIX = [[8.0, -12.0, -12.0], [-12.0, 0.0, 0.0], [-12.0, 0.0, 0.0]]
#: Claus & Boutilier (1998), the climbing game: optimum (0, 0) = 11 guarded by -30.
CLIMBING = [[11.0, -30.0, 0.0], [-30.0, 7.0, 6.0], [0.0, 0.0, 5.0]]


def penalty_game(k: float = -100.0) -> list[list[float]]:
    """Claus & Boutilier (1998), the penalty game: optima (0, 0) and (2, 2) = 10, miscoordination k <= 0."""
    k = float(k)
    if not np.isfinite(k) or k > 0:
        raise ValueError(f"penalty game: k must be a finite number <= 0, got {k}")
    return [[10.0, 0.0, k], [0.0, 2.0, 0.0], [k, 0.0, 10.0]]


#: names accepted by ``payoff=``; the algorithm spec's names are aliases
NAMED_PAYOFFS: dict[str, list[list[float]]] = {
    "nonmonotonic": NON_MONOTONIC,
    "nonmonotonic_shaped": NON_MONOTONIC_SHAPED,
    "reshaped": NON_MONOTONIC_SHAPED,
    "nonmonotonic_mild": NON_MONOTONIC_MILD,
    "pymarl2": NON_MONOTONIC_MILD,
    "climbing": CLIMBING,
    "nonmonotonic_wqmix": NON_MONOTONIC_WQMIX,
}


def as_payoff_table(payoff: str | list | np.ndarray, *, k: float | None = None) -> np.ndarray:
    """Validate a payoff given by name or as a nested list / array for 2 to 4 agents.

    Returns a float64 array of shape ``(A_0, ..., A_{n-1})``, each ``A_i >= 2``, all entries finite.
    """
    if isinstance(payoff, str):
        name = payoff.lower()
        if name == "penalty":
            return np.asarray(penalty_game(-100.0 if k is None else check_real("payoff", "k", k)), dtype=np.float64)
        if name not in NAMED_PAYOFFS:
            raise ValueError(f"payoff: unknown name {payoff!r}; named payoffs: {sorted([*NAMED_PAYOFFS, 'penalty'])}")
        if k is not None:
            raise ValueError("payoff: k only applies to the 'penalty' game")
        return np.asarray(NAMED_PAYOFFS[name], dtype=np.float64)
    if k is not None:
        raise ValueError("payoff: k only applies to the 'penalty' game")
    try:
        raw = np.asarray(payoff)
    except (ValueError, TypeError) as error:
        raise ValueError(f"payoff: must be a rectangular nested list of numbers ({error})") from error
    if raw.dtype.kind not in "iuf" or holds_bool(payoff):
        # bools (numpy reads [[True, 0], ...] as ints), strings, complex numbers and ragged or mixed lists
        raise ValueError(f"payoff: entries must be real numbers (ints or floats), got {payoff!r}")
    table = raw.astype(np.float64)
    if table.ndim < 2 or table.ndim > 4:
        raise ValueError(f"payoff: needs one axis per agent, 2 to 4 agents; got {table.ndim} axes (shape {table.shape})")
    if min(table.shape) < 2:
        raise ValueError(f"payoff: every agent needs at least 2 actions; got shape {table.shape}")
    if not np.all(np.isfinite(table)):
        raise ValueError("payoff: all entries must be finite numbers")
    return table


def optimal_joint_actions(table: np.ndarray) -> list[tuple[int, ...]]:
    """Every joint action attaining the table's maximum, in lexicographic order."""
    best = table.max()
    return [idx for idx in product(*(range(n) for n in table.shape)) if table[idx] == best]
