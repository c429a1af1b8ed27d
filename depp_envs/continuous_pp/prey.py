"""The scripted prey of Continuous Predator-Prey (docs/reference/continuous_pp.md §5, ``score_function = "min"``), batched.

Each step, every prey q draws ``S`` candidate offsets ``o_k`` uniformly in the unit disk
(``rho = sqrt(U)``, ``theta = 2 pi V``), finds its closest predator c (true positions, ties to the
lowest index), scores each candidate point ``x_k = p_q + o_k`` by its distance to ``p_c``, drops
the candidates within ``r_pred + r_prey = 0.125`` of *any* predator, and applies the best
candidate's offset ``o_k*`` as its force, unscaled (zero when every candidate is invalid).

How it is computed, exactly but fast (all copies and prey at once, no Python loop over copies):

1. Fast pass, in float32, in cache-sized chunks of copies. Since
   ``|x_k - p_c|^2 = U_k + 2 rho_k |d| cos(theta_k - phi) + |d|^2`` with ``d = p_q - p_c = |d| (cos phi, sin phi)``,
   the best candidate by distance to ``p_c`` is the argmax of ``U_k / (2|d|) + rho_k cos(theta_k - phi)``:
   one cosine per candidate, and no per-predator work.
2. The winner ``k*`` is checked (distances in float64) against every predator. Dropping invalid candidates
   can only lower the maximum, so when the winner of the unmasked pass is valid it is also the
   winner among the valid candidates (ties resolve to the lowest index in both).
3. Only the (copy, prey) rows whose winner is invalid (a predator on the far side of the prey,
   or all candidates near ``p_c``) are re-scored with the full rule (distances in float64).

Offsets are computed from the float32 samples with float32 trigonometry (``candidate_offsets``;
numpy's float32 cos/sin are vectorised, its float64 ones are not), then used in float64.
Candidates whose scores differ by less than float32 rounding may be ranked either way; the
chosen point itself is always valid by the float64 distance check, and the checked offset is
exactly the applied force.
"""

from __future__ import annotations

import numpy as np

from depp_envs.continuous_pp.physics import CATCH_DISTANCE

#: the reference's score of an invalid candidate (any negative value would do)
INVALID_SCORE = -9_999_999.0

_TWO_PI = 2.0 * np.pi


def candidate_offsets(u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Candidate offsets ``rho (cos theta, sin theta)``, ``rho = sqrt(U)``, ``theta = 2 pi V`` (float32 maths).

    ``u`` and ``v`` are float32 uniforms of any (equal) shape; the offsets are returned as float64.
    Every place that turns samples into offsets (the winner of the fast pass, the exact
    re-scoring) uses this one function, so a checked offset is the applied offset.
    """
    u = np.asarray(u, dtype=np.float32)
    theta = np.asarray(v, dtype=np.float32) * np.float32(_TWO_PI)
    radius = np.sqrt(u)
    return (radius * np.cos(theta)).astype(np.float64), (radius * np.sin(theta)).astype(np.float64)


class HeuristicPrey:
    """Vectorised prey heuristic over the (prey, copy) rows with ``S`` samples each.

    Args:
        num_envs: number of copies B.
        n_predators, n_prey: N and M.
        n_samples: candidate points per prey per step (S, default 100 in the env).
        chunk_elements: float32 elements per work array in the fast pass (cache blocking).

    The uniforms of one copy and step are ``2 * M * S`` numbers: ``U`` for prey 0..M-1 (S each),
    then ``V`` for prey 0..M-1.
    """

    def __init__(self, num_envs: int, n_predators: int, n_prey: int, n_samples: int, chunk_elements: int = 1 << 15) -> None:
        B, N, M, S = num_envs, n_predators, n_prey, n_samples
        self.num_envs, self.n_predators, self.n_prey, self.n_samples = B, N, M, S
        self.uniforms_per_step = 2 * M * S
        self.chunk = int(max(1, min(B, chunk_elements // max(1, M * S))))
        c = self.chunk
        self._rho = np.empty((c, M, S), dtype=np.float32)
        self._score = np.empty((c, M, S), dtype=np.float32)
        self._phi = np.empty((B, M, 1), dtype=np.float32)
        self._inv2d = np.empty((B, M, 1), dtype=np.float32)
        self._kstar = np.empty((B, M), dtype=np.intp)
        self._closest = np.zeros((M, B), dtype=np.intp)
        self._best = np.zeros((M, B), dtype=np.float64)
        self._prey_index = np.arange(M)[:, None]
        self._copy_index = np.arange(B)[None, :]
        self._sample_offset = (np.arange(M) * S)[None, :]
        self._mask = np.zeros((M, B), dtype=bool)
        self._gap = np.zeros((2, M, N, B), dtype=np.float64)
        self._gap_dist = np.zeros((M, N, B), dtype=np.float64)
        #: (prey, copy) rows re-scored by the exact fallback at the last call (diagnostics)
        self.fallback_rows = 0

    def forces(self, delta: np.ndarray, dist: np.ndarray, uniforms: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Write the prey forces into ``out`` ``[2, M, B]`` and return it.

        Args:
            delta: ``[2, M, N, B]`` float64 vectors ``p_q - p_j`` (prey minus predator), start of step.
            dist: ``[M, N, B]`` float64 distances ``|p_q - p_j|``.
            uniforms: ``[B, 2 M S]`` uniforms in [0, 1) (float32), the step's draws of every copy.
            out: ``[2, M, B]`` float64 output.
        """
        B, N, M, S = self.num_envs, self.n_predators, self.n_prey, self.n_samples
        MS = M * S
        # closest predator (ties -> lowest index) and the vector d = p_q - p_c
        closest, best, mask = self._closest, self._best, self._mask
        closest.fill(0)
        np.copyto(best, dist[:, 0])
        for j in range(1, N):
            np.less(dist[:, j], best, out=mask)
            np.minimum(best, dist[:, j], out=best)
            closest += mask * (j - closest)  # j where predator j is strictly closer
        dc = delta[:, self._prey_index, closest, self._copy_index]  # [2, M, B]
        self._phi[:, :, 0] = np.arctan2(dc[1], dc[0]).T
        with np.errstate(divide="ignore"):
            inv2d = 0.5 / best
        np.minimum(inv2d, 1e30, out=inv2d)  # a prey exactly on its closest predator: the farthest sample wins
        self._inv2d[:, :, 0] = inv2d.T

        # 1. fast pass: argmax_k U_k / (2|d|) + rho_k cos(theta_k - phi), in float32 chunks of copies
        u_all = uniforms[:, :MS].reshape(B, M, S)
        v_all = uniforms[:, MS : 2 * MS].reshape(B, M, S)
        rho, score = self._rho, self._score
        for r0 in range(0, B, self.chunk):
            r1 = min(B, r0 + self.chunk)
            c = r1 - r0
            rc, sc = rho[:c], score[:c]
            np.multiply(v_all[r0:r1], np.float32(_TWO_PI), out=sc)
            np.subtract(sc, self._phi[r0:r1], out=sc)
            np.cos(sc, out=sc)
            np.sqrt(u_all[r0:r1], out=rc)
            np.multiply(sc, rc, out=sc)
            np.multiply(u_all[r0:r1], self._inv2d[r0:r1], out=rc)
            np.add(sc, rc, out=sc)
            np.argmax(sc, axis=2, out=self._kstar[r0:r1])

        # 2. the winner's offset, checked in float64 against every predator
        columns = self._kstar + self._sample_offset  # [B, M] columns of the U block
        ox, oy = candidate_offsets(uniforms[self._copy_index.T, columns].T, uniforms[self._copy_index.T, columns + MS].T)
        out[0] = ox
        out[1] = oy
        gap, gap_dist = self._gap, self._gap_dist
        np.add(delta, out[:, :, None, :], out=gap)  # x_k* - p_j = o + (p_q - p_j)
        np.multiply(gap[0], gap[0], out=gap_dist)
        np.multiply(gap[1], gap[1], out=gap[1])
        np.add(gap_dist, gap[1], out=gap_dist)
        np.sqrt(gap_dist, out=gap_dist)
        bad = np.flatnonzero((gap_dist < CATCH_DISTANCE).any(axis=1))
        self.fallback_rows = int(bad.size)
        if bad.size:
            self._exact(bad, delta, u_all, v_all, out)
        return out

    def _exact(self, rows: np.ndarray, delta: np.ndarray, u_all: np.ndarray, v_all: np.ndarray, out: np.ndarray) -> None:
        """The full rule of docs/reference/continuous_pp.md §5 (distances in float64) for the flat (prey, copy) ``rows``.

        Works on ``[K, S]`` arrays (samples innermost), one predator at a time, in place.
        """
        N = self.n_predators
        q, b = np.divmod(rows, self.num_envs)
        K = rows.size
        ox, oy = candidate_offsets(u_all[b, q], v_all[b, q])  # [K, S]
        dx = delta[0][q, :, b]  # [K, N]
        dy = delta[1][q, :, b]
        closest = self._closest[q, b]
        gx = np.empty_like(ox)
        gy = np.empty_like(oy)
        hit = np.empty(ox.shape, dtype=bool)
        invalid = np.zeros(ox.shape, dtype=bool)
        score = np.empty_like(ox)
        for j in range(N):
            np.add(ox, dx[:, j : j + 1], out=gx)  # x_k - p_j = o_k + (p_q - p_j)
            np.multiply(gx, gx, out=gx)
            np.add(oy, dy[:, j : j + 1], out=gy)
            np.multiply(gy, gy, out=gy)
            np.add(gx, gy, out=gx)
            np.sqrt(gx, out=gx)  # |x_k - p_j|
            np.less(gx, CATCH_DISTANCE, out=hit)
            np.logical_or(invalid, hit, out=invalid)
            np.copyto(score, gx, where=(closest == j)[:, None])  # score: distance to p_c
        np.copyto(score, INVALID_SCORE, where=invalid)
        best = np.argmax(score, axis=1)
        k = np.arange(K)
        keep = score[k, best] >= 0.0
        out[0][q, b] = np.where(keep, ox[k, best], 0.0)
        out[1][q, b] = np.where(keep, oy[k, best], 0.0)
