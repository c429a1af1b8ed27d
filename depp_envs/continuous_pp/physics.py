"""Particle-world physics of Continuous Predator-Prey, batched over B copies (docs/reference/continuous_pp.md §1-§2).

Layout: positions and velocities are stored **entity-major**, ``[2, E, B]`` (coordinate, entity,
copy), so that every numpy operation runs along the long copy axis. The contact pairs
``(a, b)``, ``a < b``, are grouped by the shift ``s = b - a``: the differences of all pairs of one
shift are the contiguous slice difference ``pos[:, :k] - pos[:, s:s + k]``, so neither a gather nor
a scatter is needed (one subtraction per shift, two in-place additions per shift for the forces).
The contact step runs over cache-sized chunks of copies.

Entity order everywhere: predators ``0..N-1``, prey ``0..M-1``, landmarks ``0..L-1``.
"""

from __future__ import annotations

import numpy as np

# ----------------------------------------------------------------------------- constants (docs/reference/continuous_pp.md §1-§2)
DT = 0.1
DAMPING = 0.25
CONTACT_FORCE = 100.0
CONTACT_MARGIN = 1e-3
MASS = 1.0

PREDATOR_SIZE = 0.075
PREY_SIZE = 0.05
LANDMARK_SIZE = 0.2
PREDATOR_MAX_SPEED = 1.0
PREY_MAX_SPEED = 1.3
PREDATOR_ACCEL = 3.0
#: the prey's accel of the reference scenario; never applied (scripted forces bypass it, docs/reference/continuous_pp.md §5)
PREY_ACCEL = 4.0
#: a predator and a prey overlap (reward, prey invalidation) below this centre distance
CATCH_DISTANCE = PREDATOR_SIZE + PREY_SIZE

#: softplus(z) = max(z, 0) + log1p(exp(-|z|)). For -|z| below this the exp term is below 1e-260
#: and is flushed to exactly 0: it keeps ``exp`` out of its very slow subnormal range (float64
#: itself rounds the term to subnormals below -708 and to 0 below -745). In distance terms:
#: contact forces between surfaces more than 0.6 apart (below 1e-261) are zero.
SOFTPLUS_FLUSH = -600.0
#: below this, log1p(y) rounds to y in float64
LOG1P_IDENTITY = 1e-17


def softplus_penetration(gap: np.ndarray) -> np.ndarray:
    """``k * softplus(-gap / k)`` with ``k = 0.001`` (docs/reference/continuous_pp.md §2.3), on any array of ``gap = d - d_min``.

    A plain reference evaluation (allocating), used by tests and documentation; the batched step
    computes the same expression in place.
    """
    z = -np.asarray(gap, dtype=np.float64) / CONTACT_MARGIN
    tail = -np.abs(z)
    term = np.where(tail > SOFTPLUS_FLUSH, np.log1p(np.exp(np.maximum(tail, SOFTPLUS_FLUSH))), 0.0)
    return CONTACT_MARGIN * (np.maximum(z, 0.0) + term)


def balanced_chunk(total: int, largest: int) -> int:
    """Chunk length for splitting ``total`` items into equal chunks of at most ``largest`` (>= 1)."""
    largest = max(1, min(total, largest))
    n_chunks = -(-total // largest)
    return -(-total // n_chunks)


class ParticleWorld:
    """Positions, velocities and the contact / integration step of B copies of one world.

    Args:
        num_envs: number of copies B.
        n_predators, n_prey, n_landmarks: entity counts N, M, L.
        chunk_elements: (pair, copy) elements per work array: the contact step runs over chunks
            of copies that keep its temporaries in cache.

    Attributes:
        pos: ``[2, E, B]`` float64 positions (x plane, y plane; entity-major).
        vel: ``[2, E, B]`` float64 velocities; the landmark rows stay zero.
    """

    def __init__(self, num_envs: int, n_predators: int, n_prey: int, n_landmarks: int, chunk_elements: int = 1 << 16) -> None:
        B, N, M, L = num_envs, n_predators, n_prey, n_landmarks
        self.num_envs, self.n_predators, self.n_prey, self.n_landmarks = B, N, M, L
        A = N + M  # movable entities
        E = A + L
        self.n_movable, self.n_entities = A, E
        self.sizes = np.array([PREDATOR_SIZE] * N + [PREY_SIZE] * M + [LANDMARK_SIZE] * L, dtype=np.float64)
        self.max_speed = np.array([PREDATOR_MAX_SPEED] * N + [PREY_MAX_SPEED] * M, dtype=np.float64)[:, None]
        self.pos = np.zeros((2, E, B), dtype=np.float64)
        self.vel = np.zeros((2, E, B), dtype=np.float64)

        # pairs (a, a + s) grouped by shift s; landmark-landmark pairs exchange no force (forces on
        # landmarks are dropped, docs/reference/continuous_pp.md §2.3) and are left out, so a < A in every pair
        groups = []
        offset = 0
        pairs = []
        for s in range(1, E):
            k = min(A, E - s)  # first entity a in 0..k-1, second a + s
            if k <= 0:
                continue
            kb = max(0, min(k, A - s))  # pairs whose second entity is movable
            groups.append((s, k, kb, offset))
            pairs.extend((a, a + s) for a in range(k))
            offset += k
        self._groups = groups
        self.pairs = np.array(pairs, dtype=np.int64).reshape(-1, 2)
        P = self.n_pairs = offset
        self._min_dist = (self.sizes[self.pairs[:, 0]] + self.sizes[self.pairs[:, 1]])[:, None]
        # work buffers of one chunk of copies (no per-step allocation)
        self.chunk = c = balanced_chunk(B, chunk_elements // max(1, P))
        self._delta = np.zeros((2, P, c), dtype=np.float64)
        self._dist = np.zeros((P, c), dtype=np.float64)
        self._z = np.zeros((P, c), dtype=np.float64)
        self._tmp = np.zeros((P, c), dtype=np.float64)
        self._keep = np.zeros((P, c), dtype=bool)
        self._contact = np.zeros((2, A, B), dtype=np.float64)
        self._speed = np.zeros((A, B), dtype=np.float64)
        self._speed_tmp = np.zeros((A, B), dtype=np.float64)

    # ------------------------------------------------------------------------- forces
    def contact_forces(self) -> np.ndarray:
        """``[2, A, B]`` contact forces on the movable entities at the current positions (docs/reference/continuous_pp.md §2.3).

        For each pair: ``pen = k * softplus(-(d - d_min) / k)`` and ``f = contact_force * pen * (p_a - p_b) / d``,
        ``+f`` on a and ``-f`` on b; ``f = 0`` where ``d = 0``. No distance cut-off (beyond the
        flush of terms below 1e-261, see ``SOFTPLUS_FLUSH``). Returns a work buffer.
        """
        out = self._contact
        out.fill(0.0)
        if self.n_pairs == 0:
            return out
        for b0 in range(0, self.num_envs, self.chunk):
            b1 = min(self.num_envs, b0 + self.chunk)
            self._contact_chunk(self.pos[:, :, b0:b1], out[:, :, b0:b1], b1 - b0)
        return out

    def _contact_chunk(self, pos: np.ndarray, out: np.ndarray, c: int) -> None:
        """Contact forces of ``c`` copies: ``pos`` ``[2, E, c]`` in, added into ``out`` ``[2, A, c]``."""
        delta, dist, z, tmp, keep = self._delta[:, :, :c], self._dist[:, :c], self._z[:, :c], self._tmp[:, :c], self._keep[:, :c]
        for s, k, _kb, off in self._groups:
            np.subtract(pos[:, :k], pos[:, s : s + k], out=delta[:, off : off + k])
        np.multiply(delta[0], delta[0], out=dist)
        np.multiply(delta[1], delta[1], out=tmp)
        np.add(dist, tmp, out=dist)
        np.sqrt(dist, out=dist)
        # z = -(d - d_min) / k, softplus(z) = max(z, 0) + log1p(exp(-|z|)): the stable logaddexp(0, z)
        np.subtract(self._min_dist, dist, out=z)
        np.divide(z, CONTACT_MARGIN, out=z)
        np.abs(z, out=tmp)
        np.negative(tmp, out=tmp)
        np.greater(tmp, SOFTPLUS_FLUSH, out=keep)
        np.maximum(tmp, SOFTPLUS_FLUSH, out=tmp)
        np.exp(tmp, out=tmp)
        np.multiply(tmp, keep, out=tmp)
        # log1p(y) == y in float64 for y < 1e-17 (the correction y/2 is below half an ulp), and only
        # touching pairs (gap < 0.04) have a larger y: apply log1p to those alone
        near = np.nonzero(tmp > LOG1P_IDENTITY)
        if near[0].size:
            tmp[near] = np.log1p(tmp[near])
        np.maximum(z, 0.0, out=z)
        np.add(z, tmp, out=z)  # softplus(z)
        # contact_force * k * softplus / d, with the d = 0 pairs exerting no force
        np.equal(dist, 0.0, out=keep)
        np.add(dist, keep, out=tmp)  # d, or 1 where d == 0 (where p_a - p_b = 0 anyway)
        np.multiply(z, CONTACT_FORCE * CONTACT_MARGIN, out=z)
        np.divide(z, tmp, out=z)
        np.multiply(delta, z, out=delta)
        for s, k, kb, off in self._groups:
            np.add(out[:, :k], delta[:, off : off + k], out=out[:, :k])
            if kb:
                np.subtract(out[:, s : s + kb], delta[:, off : off + kb], out=out[:, s : s + kb])

    # ------------------------------------------------------------------------- integration
    def integrate(self, force: np.ndarray) -> None:
        """Semi-implicit step of the movable entities with total force ``[2, A, B]`` (docs/reference/continuous_pp.md §2.4).

        ``v <- v (1 - damping)``; ``v <- v + F / m * dt``; cap ``|v|`` at the max speed;
        ``p <- p + v * dt`` with the new velocity. Landmarks never move. ``force`` is used as
        scratch space (its values are consumed).
        """
        A = self.n_movable
        vel = self.vel[:, :A]
        np.multiply(vel, 1.0 - DAMPING, out=vel)
        np.multiply(force, DT / MASS, out=force)
        np.add(vel, force, out=vel)
        speed, tmp = self._speed, self._speed_tmp
        np.multiply(vel[0], vel[0], out=speed)
        np.multiply(vel[1], vel[1], out=tmp)
        np.add(speed, tmp, out=speed)
        np.sqrt(speed, out=speed)
        # factor = min(1, max_speed / |v|): max_speed / |v| where |v| > max_speed, else exactly 1
        np.maximum(speed, 1e-300, out=speed)
        np.divide(self.max_speed, speed, out=speed)
        np.minimum(speed, 1.0, out=speed)
        np.multiply(vel, speed, out=vel)
        pos = self.pos[:, :A]
        np.multiply(vel, DT, out=force)
        np.add(pos, force, out=pos)
