"""Pareto filtering and the knee set of MODEL.md §10 (paper §4.3)."""
from __future__ import annotations

import numpy as np
from numba import njit


def non_dominated(F: np.ndarray, ok: np.ndarray | None = None, chunk: int = 256,
                  known: int = 0) -> np.ndarray:
    """Sorted indices of the rows of F (n, m) that no other ok row dominates (minimisation).

    Rows with ok False (or non-finite objectives) are never returned and dominate nothing.
    Identical rows do not dominate each other, so duplicates are all kept.
    The first `known` rows may be a front found before (none dominates another): they are
    then compared with the other rows only, which costs a front merged with a few new rows
    next to nothing instead of its size squared.
    """
    F = np.asarray(F, dtype=float)
    valid = np.all(np.isfinite(F), axis=1)
    if ok is not None:
        valid &= np.asarray(ok, dtype=bool)
    idx = np.flatnonzero(valid)
    old, idx = idx[idx < known], idx[idx >= known]
    G = F[idx]
    # A dominating row has a smaller (floating, hence monotone) sum, or an equal sum and is
    # lexicographically smaller, so in this order every row's dominators come before it;
    # and a dominated row always has a non-dominated dominator, so comparing each block of
    # rows with the front found so far and with its own survivors is enough. The known
    # front's rows count as found before, dominated or not: whatever they dominate is.
    order = np.lexsort(tuple(G[:, ::-1].T) + (G.sum(axis=1),))
    front = F[old]
    kept: list[np.ndarray] = [np.arange(0)]
    for start in range(0, order.size, chunk):
        rows = order[start:start + chunk]
        block = G[rows]
        alive = ~dominated_by(front, block)
        rows, block = rows[alive], block[alive]
        alive = ~dominated_by(block, block)
        kept.append(rows[alive])
        front = np.concatenate([front, block[alive]])
    new = idx[np.concatenate(kept)]
    # a known row dominated by any row is dominated by a non-dominated new one, as no known
    # row dominates another
    old = old[~dominated_by(F[new], F[old])]
    return np.sort(np.concatenate([old, new]))


def dominated_by(P: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """For each row of Q, whether some row of P dominates it."""
    P = np.ascontiguousarray(P, dtype=float)
    Q = np.ascontiguousarray(Q, dtype=float)
    if P.ndim != 2 or Q.ndim != 2 or (len(P) and len(Q) and P.shape[1] != Q.shape[1]):
        raise ValueError(f'P and Q must be (n, m) with the same m, got {P.shape} and {Q.shape}')
    return _dominated_by(P, Q)


@njit(cache=True)
def _dominated_by(P: np.ndarray, Q: np.ndarray) -> np.ndarray:
    # Pair by pair with an early exit: a dominated row usually meets a dominator long before
    # the end of P, where comparing whole (Q, P) matrices always pays for every pair.
    out = np.zeros(Q.shape[0], np.bool_)
    for i in range(Q.shape[0]):
        for k in range(P.shape[0]):
            strictly = False
            for j in range(Q.shape[1]):
                if not P[k, j] <= Q[i, j]:   # NaN compares false: it dominates nothing
                    break
                strictly = strictly or P[k, j] < Q[i, j]
            else:
                if strictly:
                    out[i] = True
                    break
    return out


def knee_set(F: np.ndarray, c: float = 100.0, k: int = 15) -> np.ndarray:
    """Sorted indices of the knee set of a Pareto front F (s, m): at most k points (paper §4.3).

    With r_min, r_max the componentwise min and max of F and Delta = ||r_max - r_min|| / c,
    the paper keeps the points inside the ball B(r_min, j*Delta) for the smallest integer
    j >= 1 for which the ball holds at least k points. A ball can hold far more than k
    (a front dense near r_min, or objectives that do not depend on some variables, so
    that whole slabs of designs share one objective vector), so the set is reduced, the
    same way every time:
    1. rows with identical objective vectors count once: the first row (lowest index);
    2. j is the smallest for which the ball holds at least k such distinct rows;
    3. of those, the k nearest to r_min are kept; equal distances are ordered by the
       objectives (lexicographically), then by index. These are the k distinct rows
       nearest to r_min, whatever c is (c is kept for the paper's definition).
    A front with fewer than k distinct rows gives one row per distinct vector.
    F is used as given, so pass it in normalised objective space (a problem normalised by
    a baseline, such as the gear's, already is).
    """
    F = np.asarray(F, dtype=float)
    if F.ndim != 2:
        raise ValueError(f'F must be (s, m), got shape {F.shape}')
    if c <= 0 or k < 1:
        raise ValueError('knee_set needs c > 0 and k >= 1')
    if F.shape[0] == 0:
        return np.arange(0)
    _, first = np.unique(F, axis=0, return_index=True)
    distinct = np.sort(first)
    G = F[distinct]
    dist = np.linalg.norm(G - G.min(axis=0), axis=1)
    # The smallest ball holding k distinct rows holds the k nearest ones, so keeping the k
    # nearest of the ball is keeping the k nearest of the front; c only sets the ring width
    # of the paper's rule and cannot change which k these are.
    order = np.lexsort((distinct, *G[:, ::-1].T, dist))   # the last key sorts first
    return np.sort(distinct[order[:k]])
