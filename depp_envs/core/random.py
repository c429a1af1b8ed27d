"""Per-copy random streams that can be drawn from for all copies at once.

Every copy ``j`` of a batched environment owns its own ``numpy.random.Generator``
(seeded with ``seed + j``, docs/reference/interfaces.md §9). Calling B generators one by one on every step
would put a Python loop over environments in the hot path, so each copy's generator fills a
private block of uniforms ahead of time and the block is consumed by vectorised slicing. When a
draw needs more numbers than a copy has left, the unread tail moves to the front of the block and
the generator fills the rest, so a copy reads exactly its generator's sequence of numbers, in
order, whatever the block size. A copy's stream therefore depends only on its own seed and its
own consumption, never on the batch size or on the other copies: copy ``j`` of a ``B = 64``
batch reproduces a ``B = 1`` run seeded with ``seed + j`` bit for bit.
"""

from __future__ import annotations

import numpy as np

from depp_envs.core import threads
from depp_envs.core.checks import check_seed

_BUFFER_ELEMENTS = 1 << 22  # total float64 numbers held per stream across all copies (32 MiB)


class CopyStreams:
    """Buffered uniform streams, one ``numpy.random.Generator`` per environment copy.

    Args:
        num_envs: number of copies B.
        block: numbers buffered per copy; by default sized so that all copies together
            hold about four million numbers (at least 64, at most 4096 per copy).
        dtype: float64 (default) or float32 uniforms (``Generator.random(dtype=...)``).
    """

    def __init__(self, num_envs: int, block: int | None = None, dtype: type = np.float64) -> None:
        if block is None:
            block = int(np.clip(_BUFFER_ELEMENTS // max(num_envs, 1), 64, 4096))
        if np.dtype(dtype) not in (np.dtype(np.float64), np.dtype(np.float32)):
            raise ValueError(f"CopyStreams: dtype must be float64 or float32, got {dtype}")
        self.num_envs = num_envs
        self.block = block
        self.dtype = np.dtype(dtype)
        self.generators: list[np.random.Generator] = []
        self._buffer = np.empty((num_envs, block), dtype=self.dtype)
        self._position = np.full(num_envs, block, dtype=np.int64)
        # while all positions are equal ("aligned"), draws for all copies are a plain slice and the
        # common position lives in the Python int ``_head``; ``_position`` is then brought up to date
        # only when a per-copy operation needs it (``_sync``)
        self._aligned = True
        self._head = block

    def seed(self, seeds: np.ndarray | list[int] | list[np.random.SeedSequence]) -> None:
        """Re-create every copy's generator, one seed (int or SeedSequence) per copy."""
        if len(seeds) != self.num_envs:
            raise ValueError(f"seed: expected {self.num_envs} seeds, got {len(seeds)}")
        self.generators = [np.random.default_rng(s) for s in seeds]
        self._position[:] = self.block
        self._aligned = True
        self._head = self.block

    def _sync(self) -> None:
        """Write the aligned head back to the per-copy positions."""
        if self._aligned:
            self._position[:] = self._head

    def _refill(self, copies: np.ndarray) -> None:
        """Move each listed copy's unread tail to the front of its block and fill the rest.

        Big refills are shared by a few threads (numpy's generators fill arrays without the GIL);
        each copy's generator and row belong to one thread, so the numbers are the same.
        """
        listed = copies.tolist()
        threads.run_in_blocks(self._refill_rows, len(listed), threads.blocks_for(len(listed), _THREADED_REFILL_COPIES), listed)
        self._position[copies] = 0

    def _refill_rows(self, copies: list[int], first: int, last: int) -> None:
        positions = self._position
        for j in copies[first:last]:
            row = self._buffer[j]
            p = int(positions[j])
            rest = self.block - p
            if rest:
                row[:rest] = row[p:].copy()
            self.generators[j].random(dtype=self.dtype, out=row[rest:])

    def uniform(self, k: int) -> np.ndarray:
        """Return ``[B, k]`` uniforms in [0, 1), k from each copy's stream (a view, read it at once)."""
        if k > self.block:
            raise ValueError(f"uniform: k={k} exceeds the stream block of {self.block}")
        if self._aligned:
            p = self._head
            if p + k > self.block:
                self._sync()
                self._refill(np.arange(self.num_envs))
                p = 0
            self._head = p + k
            return self._buffer[:, p : p + k]
        return self.uniform_for(np.arange(self.num_envs), k)

    def uniform_for(self, copies: np.ndarray, k: int) -> np.ndarray:
        """Return ``[len(copies), k]`` uniforms, k from the stream of each listed copy."""
        if k > self.block:
            raise ValueError(f"uniform_for: k={k} exceeds the stream block of {self.block}")
        copies = np.asarray(copies, dtype=np.int64)
        if copies.size == 0:
            return np.empty((0, k), dtype=self.dtype)
        self._sync()
        starts = self._position[copies]
        short = copies[starts + k > self.block]
        if short.size:
            self._refill(short)
            starts = self._position[copies]
        out = self._buffer[copies[:, None], starts[:, None] + np.arange(k)]
        self._position[copies] = starts + k
        self._aligned = bool(np.all(self._position == self._position[0]))
        if self._aligned:
            self._head = int(self._position[0])
        return out


#: refills of at least this many copies are shared by the worker threads (depp_envs.core.threads)
_THREADED_REFILL_COPIES = 256


def copy_seeds(seed: int | None, num_envs: int) -> list:
    """Seeds for B copies: ``seed + j`` (docs/reference/interfaces.md §9), or fresh entropy when seed is None."""
    seed = check_seed("", seed)
    if seed is None:
        return np.random.SeedSequence().spawn(num_envs)
    return [seed + j for j in range(num_envs)]
