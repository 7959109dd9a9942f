"""Multi-objective steepest descent direction of Fliege and Svaiter (MODEL.md §9, Eq. 21-22).

The dual QP  min 0.5*||J^T lam||^2  s.t. sum(lam) = 1, lam >= 0  is the minimum-norm point
of the convex hull of the objective gradients. For the few objectives of a design problem
(m <= 5) it is solved exactly by enumerating supports: on each support S the equality-
constrained minimiser comes from one small KKT system; the QP optimum is the feasible
candidate with the least objective, because the optimum's own support is among them and
every other feasible candidate is a feasible point of the same convex QP.
All of this is vectorised over a stack of Jacobians (one per cell).
"""
from __future__ import annotations

from itertools import combinations

import numpy as np

from lg_ros.fixed_linalg import matmul, solve

_FEASIBILITY_TOL = 1e-10


def _supports(m: int) -> list[tuple[int, ...]]:
    return [s for k in range(1, m + 1) for s in combinations(range(m), k)]


def pareto_descent(J: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Direction v = -J^T lam and multipliers lam for one (m, N) or many (B, m, N) Jacobians.

    `||v|| = 0` marks a Pareto-critical point; otherwise `J @ v <= -||v||^2` componentwise,
    so v decreases every objective.
    """
    J = np.asarray(J, dtype=float)
    single = J.ndim == 2
    if single:
        J = J[None]
    if J.ndim != 3:
        raise ValueError(f'J must be (m, N) or (B, m, N), got shape {J.shape}')
    B, m, _ = J.shape
    G = matmul(J, J.transpose(0, 2, 1))  # (B, m, m) Gram matrix of the gradients
    best_value = np.full(B, np.inf)
    best_lam = np.zeros((B, m))
    scale = np.maximum(np.einsum('bii->b', G), np.finfo(float).tiny)  # for relative tolerances
    for support in _supports(m):
        idx = np.array(support)
        k = idx.size
        if k == 1:
            lam_s = np.ones((B, 1))
        else:
            # KKT of min 0.5 lam^T G_S lam, 1^T lam = 1:  [G_S 1; 1^T 0] [lam; -mu] = [0; 1]
            kkt = np.zeros((B, k + 1, k + 1))
            kkt[:, :k, :k] = G[:, idx[:, None], idx[None, :]] / scale[:, None, None]
            kkt[:, :k, k] = 1.0
            kkt[:, k, :k] = 1.0
            rhs = np.zeros((B, k + 1))
            rhs[:, k] = 1.0
            # Affinely dependent gradients make G_S singular: the solve is then non-finite
            # and the support is dropped, since a smaller one reaches the same minimum.
            sol = solve(kkt, rhs)
            lam_s = sol[:, :k]
            residual = np.abs(np.einsum('bij,bj->bi', kkt, sol) - rhs).max(axis=1)
            bad = ~(residual <= 1e-8) | ~(lam_s.min(axis=1) >= -_FEASIBILITY_TOL)
            lam_s = np.clip(lam_s, 0.0, None)
            lam_s /= np.maximum(lam_s.sum(axis=1, keepdims=True), np.finfo(float).tiny)
        lam = np.zeros((B, m))
        lam[:, idx] = lam_s
        value = np.einsum('bi,bij,bj->b', lam, G, lam)
        if k > 1:
            value[bad] = np.inf
        better = value < best_value * (1.0 - 1e-12) - 1e-300
        best_value = np.where(better, value, best_value)
        best_lam[better] = lam[better]
    v = -np.einsum('bi,bij->bj', best_lam, J)
    if single:
        return v[0], best_lam[0]
    return v, best_lam


def projected_descent(J: np.ndarray, at_lower: np.ndarray, at_upper: np.ndarray) -> np.ndarray:
    """Fliege-Svaiter directions (B, N) on a box face: components pointing out are held.

    at_lower / at_upper (B, N) mark the coordinates at a bound. Where the free direction
    points out of the box there, that coordinate is held and the direction recomputed
    without it, until none points out: the projected steepest descent on the face.
    """
    B, m, N = J.shape
    held = np.zeros((B, N), bool)
    v = np.zeros((B, N))
    todo = np.ones(B, bool)
    for _ in range(N + 1):
        idx = np.flatnonzero(todo)
        if idx.size == 0:
            break
        v_idx, _ = pareto_descent(np.where(held[idx, None, :], 0.0, J[idx]))
        v[idx] = v_idx
        outward = ((at_lower[idx] & (v_idx < 0)) | (at_upper[idx] & (v_idx > 0))) & ~held[idx]
        newly = outward.any(axis=1)
        held[idx] |= outward
        todo[:] = False
        todo[idx[newly]] = True
    return v
