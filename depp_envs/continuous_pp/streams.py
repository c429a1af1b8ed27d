"""Random streams of Continuous Predator-Prey: the core's per-copy streams, sized for this task.

The prey draw ``2 * M * S`` uniforms per copy and step (200 for 3a). Two details matter:

- **Block multiple of the per-call draw.** :class:`~depp_envs.core.random.CopyStreams` carries a
  block's unread tail over a refill, so any block size gives the same stream; a block that is an
  exact multiple of the draw size also never has to move a tail, which keeps refills cheap.
- **float32 for the prey samples.** The candidate offsets only feed a best-of-S choice; drawing
  them as float32 (24-bit uniforms, ``CopyStreams(..., dtype=np.float32)``) halves the buffer and
  feeds the float32 fast pass without a conversion. Reset positions stay float64.
"""

from __future__ import annotations

import numpy as np

#: about this many buffered numbers per stream over all copies
_TARGET_ELEMENTS = 1 << 24


def block_for(num_envs: int, draw: int, max_draws: int = 64) -> int:
    """A block of whole draws: ``draw * r`` with ``1 <= r <= max_draws``, about 16M numbers in all."""
    draw = max(1, int(draw))
    r = int(np.clip(_TARGET_ELEMENTS // max(1, num_envs * draw), 1, max_draws))
    return draw * r
