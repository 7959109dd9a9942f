"""Global exploration for the polish: regions the cell grid is too coarse to see.

The cell map sees no feature smaller than a cell, and descent from the cell set stays in
the cell set's basins. An objective that jumps with the design (a count of oscillations,
a threshold crossed) can hold a better region, smaller than a cell, that no cell centre
lands in and no local step reaches. So the polish spends a share of its budget here:
half on a scrambled Halton sample of the box, half on blend crossover of pairs drawn
from that sample and the front found so far: a child x_a + t (x_b - x_a) with t uniform
in [-0.5, 1.5] (inside and beyond the pair), each coordinate moved with probability 1/N
by a normal step of MUTATION_SCALE of its range, clipped to the box. The sample stays a
parent even where the front dominates it, so a region whose first samples are dominated
is still searched between them. The random numbers come from a generator with a fixed
seed and every batch goes through the run's cache, so the stage is deterministic and
resumes exactly.
"""
from __future__ import annotations

from typing import Protocol

import numpy as np
from scipy.stats import qmc

SEED = 0
MUTATION_SCALE = 0.05     # of each coordinate's range
_ROUNDS = 20              # crossover batches (the front is recomputed between them)
_MIN_BATCH = 16


class Evaluator(Protocol):
    """The polish's budgeted evaluator in normalised coordinates."""

    phase: int
    spent: int

    def fits(self, x: np.ndarray) -> int: ...
    def __call__(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...
    def front_x(self) -> np.ndarray: ...


def explore(evaluate: Evaluator, dim: int, budget: int) -> int:
    """Spend up to `budget` evaluations exploring the unit box; returns the designs asked."""
    if budget <= 0:
        return 0
    rng = np.random.default_rng(SEED)
    limit, stop = evaluate.phase, evaluate.spent + budget
    evaluate.phase = min(limit, stop)
    sample = qmc.Halton(dim, scramble=True, seed=SEED).random(budget // 2)
    sample = sample[:evaluate.fits(sample)]
    asked = len(sample)
    if asked:
        evaluate(sample)
    batch = max(_MIN_BATCH, -(-(budget - asked) // _ROUNDS))
    for _ in range(4 * _ROUNDS):       # a cap: children that are all cache hits cost nothing
        if evaluate.spent >= evaluate.phase:
            break
        parents = np.concatenate([evaluate.front_x(), sample])
        a, b = rng.integers(0, len(parents), (2, batch))
        t = rng.uniform(-0.5, 1.5, (batch, 1))
        moved = rng.random((batch, dim)) < 1.0 / dim
        step = rng.normal(0.0, MUTATION_SCALE, (batch, dim))
        kids = np.clip(parents[a] + t * (parents[b] - parents[a]) + moved * step, 0.0, 1.0)
        fit = evaluate.fits(kids)
        if fit:
            evaluate(kids[:fit])
        asked += fit
        if fit < batch:
            break
    evaluate.phase = limit
    return asked
