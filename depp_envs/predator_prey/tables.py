"""Cell encodings and the precomputed rule tables of Discrete Predator-Prey.

The world of every copy lives in two padded grids (all copies in one flat buffer each):

- the **class grid** (``uint8``, one byte per cell) says what a prey or a moving predator sees in
  a cell: ``0`` empty, ``1`` an active predator that chose ``catch`` this step, ``2`` any other
  predator on the grid (active, or frozen with ``remove_frozen=False``), ``3`` anything else that
  blocks (a stag, a hare, a wall). A cell is free iff its class is 0, and the classes of the four
  neighbours of a prey form an 8-bit key;
- the **presence grid** (``uint8``, three bytes per cell) is the (H, W, 3) occupancy grid of
  docs/reference/discrete_pp.md §1: active predators, live stags, live hares. It is refreshed from the entity
  positions once per step; observations and the state are cut straight out of it.

Every per-prey decision of docs/reference/discrete_pp.md §5.3 (the capture test, the miscapture punishment,
resting, the uniform choice among free directions) is one lookup in :func:`prey_outcome_table`
indexed by (prey type, direction draw, key). Random orders come from a table of all
permutations (:func:`permutation_table`) indexed by one uniform draw.
"""

from __future__ import annotations

import functools
import itertools
import math

import numpy as np

from depp_envs.predator_prey.config import DiscretePPConfig

# cell classes
EMPTY, CATCHER, PREDATOR, BLOCKER = 0, 1, 2, 3
WALL = BLOCKER
FROZEN = PREDATOR  # a frozen predator left on the grid (remove_frozen=False) blocks and is next to prey
# presence channels
CH_PREDATOR, CH_STAG, CH_HARE = 0, 1, 2

#: actions: index -> (drow, dcol) (docs/reference/discrete_pp.md §3)
ACTION_NAMES = ("right", "down", "left", "up", "stay", "catch")
MOVES = ((0, 1), (1, 0), (0, -1), (-1, 0))
STAY, CATCH = 4, 5

#: the direction draw takes DRAWS values; DRAWS is divisible by 1, 2, 3 and 4, so
#: ``draw * n_free // DRAWS`` is uniform over the n_free free directions
DRAWS = 12
#: the extra column used when a prey rests (p_rest)
REST_COLUMN = DRAWS
COLUMNS = DRAWS + 1
KEYS = 256

# prey outcome fields (rows of the table, so that one prey turn is contiguous over the copies)
F_ZERO, F_CLASS, F_DISPLACEMENT, F_CAPTURED, F_OUTCOME = range(5)
N_FIELDS = 5

STAG_TYPE, HARE_TYPE, DEAD_TYPE = 0, 1, 2
PREY_CHANNEL = (CH_STAG, CH_HARE)

#: random orders of up to this many entities come from the permutation table (8! rows)
MAX_TABLE_ORDER = 8


def neighbour_classes(key: int) -> tuple[int, int, int, int]:
    """Split an 8-bit key into the classes of the (right, down, left, up) neighbours."""
    return (key & 3, (key >> 2) & 3, (key >> 4) & 3, (key >> 6) & 3)


class OutcomeIndex:
    """Numbering of prey outcomes: ``type * 11 + direction + 5 * miscaptured`` or ``type * 11 + 10`` (captured).

    Directions 0-3 are moves, 4 is resting. Outcome ``22`` is "dead prey, nothing happens".
    """

    PER_TYPE = 11
    NOOP = 2 * PER_TYPE
    COUNT = NOOP + 1

    @staticmethod
    def live(prey_type: int, direction: int, miscaptured: bool) -> int:
        return prey_type * OutcomeIndex.PER_TYPE + direction + 5 * int(miscaptured)

    @staticmethod
    def captured(prey_type: int) -> int:
        return prey_type * OutcomeIndex.PER_TYPE + 10


def decide(cfg: DiscretePPConfig, prey_type: int, draw: int, key: int) -> tuple[bool, bool, int]:
    """The rules of one prey turn (docs/reference/discrete_pp.md §5.3) for neighbour classes ``key``.

    Returns ``(captured, miscaptured, direction)`` with direction 0-3 (move) or 4 (rest).
    ``draw`` is the direction draw in ``0..DRAWS-1``, or ``REST_COLUMN`` when the rest test fired.
    """
    classes = neighbour_classes(key)
    free = [d for d in range(4) if classes[d] == EMPTY]
    n_catch = sum(1 for c in classes if c == CATCHER)
    next_to_agent = any(c in (CATCHER, PREDATOR) for c in classes)
    miscaptured = False
    if cfg.capture_action:
        required = cfg.capture_action_conditions[prey_type]
        captured = n_catch >= required
        miscaptured = 1 <= n_catch < required
    else:
        captured = len(free) <= cfg.capture_conditions[prey_type]
    if cfg.prevent_cannibalism:
        captured = captured and next_to_agent
    if captured:
        return True, False, 4
    if not free or draw == REST_COLUMN:
        return False, miscaptured, 4
    return False, miscaptured, free[draw * len(free) // DRAWS]


@functools.lru_cache(maxsize=64)
def prey_outcome_table(cfg: DiscretePPConfig, width: int) -> np.ndarray:
    """``[N_FIELDS, 3 * COLUMNS * KEYS]`` int16 table (int32 for very wide worlds) indexed by ``type_offset + draw * KEYS + key``.

    Cached per configuration (read-only). Fields: a zero and the class written to the prey's old
    and new cell, the cell displacement, the captured flag and the outcome index. Dead prey
    (type 2) never act; they sit on a wall cell outside the world, which gets its wall class
    written back.
    """
    displacement = [dc + dr * width for dr, dc in MOVES] + [0]
    table = np.zeros((N_FIELDS, 3, COLUMNS, KEYS), dtype=np.int64)
    for prey_type in (STAG_TYPE, HARE_TYPE):
        for draw in range(COLUMNS):
            for key in range(KEYS):
                captured, miscaptured, direction = decide(cfg, prey_type, draw, key)
                if captured:
                    table[:, prey_type, draw, key] = (0, EMPTY, 0, 1, OutcomeIndex.captured(prey_type))
                else:
                    d = displacement[direction]
                    outcome = OutcomeIndex.live(prey_type, direction, miscaptured)
                    table[:, prey_type, draw, key] = (0, BLOCKER, d, 0, outcome)
    table[:, DEAD_TYPE] = np.array([0, WALL, 0, 0, OutcomeIndex.NOOP])[:, None, None]
    dtype = np.int16 if width < np.iinfo(np.int16).max else np.int32
    table = table.reshape(N_FIELDS, -1).astype(dtype)
    table.flags.writeable = False
    return table


def type_offset(prey_type: int) -> int:
    """Offset of a prey type in the flattened outcome table."""
    return prey_type * COLUMNS * KEYS


def outcome_rewards(cfg: DiscretePPConfig) -> np.ndarray:
    """``[2, OutcomeIndex.COUNT]`` float64: row 0 the reward of each outcome, row 1 its miscapture count."""
    table = np.zeros((2, OutcomeIndex.COUNT), dtype=np.float64)
    for prey_type, reward in ((STAG_TYPE, cfg.reward_stag), (HARE_TYPE, cfg.reward_hare)):
        table[0, OutcomeIndex.captured(prey_type)] = reward
        for direction in range(5):
            index = OutcomeIndex.live(prey_type, direction, True)
            table[0, index] = cfg.miscapture_punishment
            table[1, index] = 1.0
    return table


@functools.cache
def permutation_table(n: int) -> np.ndarray:
    """All ``n!`` permutations of ``range(n)`` (lexicographic), ``uint8``; row ``floor(u * n!)`` is a uniform order."""
    if n > MAX_TABLE_ORDER:
        raise ValueError(f"permutation_table: n={n} exceeds {MAX_TABLE_ORDER}")
    table = np.array(list(itertools.permutations(range(n))), dtype=np.uint8).reshape(math.factorial(n), n)
    table.flags.writeable = False
    return table
