"""Random streams of Continuous Predator-Prey: the core's per-copy streams, sized for this task.

The prey draw ``2 * M * S`` uniforms per copy and step (200 for 3a). Two details matter:

- **Block multiple of the per-call draw.** :class:`~depp_envs.core.random.CopyStreams` discards
  the tail of a block that cannot hold a whole draw. With a block that is an exact multiple of the
  draw size nothing is ever discarded, so a copy's stream does not depend on the block size (which
  the core picks from the batch size): copy j of any batch reproduces a ``B = 1`` env seeded
  ``seed + j`` bit for bit.
- **float32 for the prey samples.** The candidate offsets only feed a best-of-S choice; drawing
  them as float32 (24-bit uniforms, ``Generator.random(dtype=float32)``) halves the buffer and
  feeds the float32 fast pass without a conversion. Reset positions stay float64.
"""

from __future__ import annotations

import numpy as np

from depp_envs.core.random import CopyStreams

#: about this many buffered numbers per stream over all copies
_TARGET_ELEMENTS = 1 << 24


def block_for(num_envs: int, draw: int, max_draws: int = 64) -> int:
    """A block of whole draws: ``draw * r`` with ``1 <= r <= max_draws``, about 16M numbers in all."""
    draw = max(1, int(draw))
    r = int(np.clip(_TARGET_ELEMENTS // max(1, num_envs * draw), 1, max_draws))
    return draw * r


class Float32CopyStreams(CopyStreams):
    """:class:`CopyStreams` whose buffered uniforms are float32 (``Generator.random(dtype=float32)``)."""

    def __init__(self, num_envs: int, block: int) -> None:
        super().__init__(num_envs, block=block)
        self._buffer = np.empty((num_envs, block), dtype=np.float32)

    def _refill(self, copies: np.ndarray) -> None:
        for j in copies.tolist():
            self.generators[j].random(dtype=np.float32, out=self._buffer[j])
        self._position[copies] = 0
