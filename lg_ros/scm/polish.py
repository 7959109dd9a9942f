"""Sub-cell polishing of the Pareto cell set: continuous multi-objective steepest descent.

SCM returns cell centres, so its points sit up to half a cell from the Pareto set. After
the last level, each start (a Pareto cell's centre) follows the same Fliege-Svaiter
direction and Armijo rule as the cell map, but as a continuous method: the step
x + t v starts at t = 1, capped at one cell width, and halves freely until Armijo holds;
the Jacobian comes from forward differences `fd_step` cell widths long (backward at the
upper face). Components pointing out of the box at a bound are held (the projected
descent on the face, as in the cell map) and a step is clipped to the box, so a Pareto
set on a bound is reached exactly. A start stops when ||v|| < tolerance, when its step
collapses below a tenth of the difference step, after `iterations` steps, or when the
evaluation budget is spent.

Budget: the starts' descents may spend half of it (START_SHARE). Without enough for every
start (about 4 steps each), the starts are a subset spread over the front (farthest-point
order in range-normalised objectives, from the point of lowest first objective). Then the
front's ends are extended: from the point best in each objective, that objective alone is
descended (the cell set can miss the ends, a cell there mapping out of the set). Then the
front is filled: new starts at the design midpoints of the longest gaps between
neighbouring front points (in normalised objectives), round after round, until no gap is
longer than `GAP_FLOOR`, the front holds more than MAX_FILL_FRONT points or only the
exploration's share is left. A midpoint that no point found so far dominates is kept as it
is (between two points of a Pareto set it usually lies on it, for one evaluation); a
dominated one is off the set and is polished like a start.

Exploration (`explore`, a share of the budget; lg_ros.scm.explore) comes last, once the
front is polished: a quasi-random sample of the whole box and crossover of front designs,
for better regions smaller than a cell that neither the cell set nor local descent from
it reaches (an objective that jumps with the design). The designs it adds to the front
are off the Pareto set in general, so they descend like starts, then the ends are
extended again and the front filled with what is left (AFTER_SHARE of the budget is kept
for this).

The automatic budget (AUTO_SHARE) is as many evaluations as the cell levels spent: the
polish stops earlier once every start has stopped and the gaps are closed (but the
exploration's share is always spent).

Everything goes through the run's evaluation cache in whole batches, in an order fixed by
the inputs, so a polished run is deterministic and resumes exactly from a checkpoint.
The result is the non-dominated union of the cell set and every feasible design evaluated
here. In a constrained problem a step is accepted only onto a feasible design (a walk stops
at the constraint boundary), while a difference probe may be infeasible: its objectives
still give the slope.
"""
from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numba import njit

from lg_ros.scm.descent import projected_descent
from lg_ros.scm.explore import explore
from lg_ros.scm.pareto import dominated_by, non_dominated

GAP_FLOOR = 1e-3          # gaps shorter than this (normalised objectives) are not filled
MAX_FILL_FRONT = 4000     # a front this large is dense enough: no more filling (the gap
                          # search costs front size squared)
_STEPS_PER_START = 4      # steps a start is expected to take, for sizing the start set
_MAX_HALVINGS = 30
_MAX_FILL_ROUNDS = 12


@dataclass(frozen=True)
class PolishSettings:
    iterations: int = 20          # steps per start at most
    tolerance: float = 1e-4       # ||v|| (normalised design units) below which a start stops
    budget: int = 0               # evaluations; 0 = automatic (AUTO_SHARE of the mapping's)
    fd_step: float = 0.01         # forward-difference step, in cell widths of the last grid
    explore: float = 0.3          # share of the budget for global exploration (0 = none)
    armijo_beta: float = 1e-4


AUTO_SHARE = 1.0          # automatic budget: this share of the cell levels' evaluations
START_SHARE = 0.5         # the starts' descents spend at most this share of the budget
MAX_EXPLORE = 0.4         # the starts may take half, AFTER_SHARE is kept after exploring
AFTER_SHARE = 0.1         # with exploration on, kept to polish what it adds to the front


@dataclass(frozen=True)
class PolishStats:
    starts: int           # cell centres polished
    fill_starts: int      # starts added between neighbouring front points
    explored: int         # designs asked for by the global exploration
    steps: int            # accepted descent steps, all starts together
    converged: int        # starts stopped by ||v|| < tolerance
    evaluations: int      # distinct designs first evaluated by the polish
    budget: int
    wall_time: float


@dataclass
class _Walk:
    """The iterates of a set of starts, in normalised coordinates."""

    x: np.ndarray
    f: np.ndarray
    active: np.ndarray
    steps: int = 0
    converged: int = 0


class _Evaluator:
    """The run's cache seen in normalised coordinates, with the polish's budget, keeping
    every successful design it evaluates for the final union."""

    def __init__(self, cache, lower: np.ndarray, upper: np.ndarray, budget: int,
                 report: Callable[[int, int], None] | None) -> None:
        self.cache, self.lower, self.span = cache, lower, upper - lower
        self.total, self.start, self.report = int(budget), cache.reached, report
        self.phase = self.total              # the spending limit of the current phase
        self.seen_x: list[np.ndarray] = []
        self.seen_f: list[np.ndarray] = []
        self.known = 0                       # leading seen rows that are a front already

    @property
    def spent(self) -> int:
        return self.cache.reached - self.start

    def fits(self, x: np.ndarray) -> int:
        """How many leading rows of x can be evaluated without passing the budget (or the
        current phase's share of it)."""
        fresh = self.cache.fresh_prefix(self.lower + x * self.span)
        return int(np.searchsorted(fresh, min(self.total, self.phase) - self.spent,
                                   side='right'))

    def __call__(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Objectives and ok (evaluated and feasible) of designs x."""
        F, ran, violation = self.probe(x)
        return F, ran & (violation <= 0.0)

    def probe(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Objectives, evaluated flags and violations of designs x: a difference probe may
        be infeasible, its objectives still give the slope."""
        X = self.lower + x * self.span
        F, ran, violation = self.cache.evaluate_with_violation(X)
        ok = ran & (violation <= 0.0)
        self.seen_x.append(X[ok])
        self.seen_f.append(F[ok])
        if self.report is not None:
            self.report(self.spent, self.total)
        return F, ran, violation

    def front(self) -> tuple[np.ndarray, np.ndarray]:
        """The non-dominated designs of everything seen (merged in as it comes: the front
        of a union is the front of the old front and the new rows)."""
        X, F = np.concatenate(self.seen_x), np.concatenate(self.seen_f)
        keep = _unique_rows(X, non_dominated(F, known=self.known))
        self.seen_x, self.seen_f = [X[keep]], [F[keep]]
        self.known = len(keep)
        return X[keep], F[keep]

    def front_x(self) -> np.ndarray:
        """The front's designs in normalised coordinates."""
        return (self.front()[0] - self.lower) / self.span


def polish(cell_x: np.ndarray, cell_f: np.ndarray, cache, lower: np.ndarray,
           upper: np.ndarray, h: np.ndarray, settings: PolishSettings, budget: int,
           report: Callable[[int, int], None] | None = None
           ) -> tuple[np.ndarray, np.ndarray, PolishStats]:
    """Polish the cell set (cell_x in design units); returns the final set and the stats."""
    started = time.perf_counter()
    evaluate = _Evaluator(cache, lower, upper, budget, report)
    evaluate.seen_x.append(cell_x)
    evaluate.seen_f.append(cell_f)
    dim = lower.size
    n_starts = min(len(cell_f), max(1, int(START_SHARE * budget)
                                    // (_STEPS_PER_START * (dim + 1))))
    chosen = np.sort(_spread_order(cell_f, n_starts))
    walk = _Walk((cell_x[chosen] - lower) / evaluate.span, cell_f[chosen].copy(),
                 np.ones(n_starts, bool))
    evaluate.phase = int(START_SHARE * evaluate.total)
    _descend(walk, evaluate, h, settings)
    evaluate.phase = evaluate.total
    steps, converged = walk.steps, walk.converged
    reserve = int(settings.explore * evaluate.total)
    after = int(AFTER_SHARE * evaluate.total) if reserve else 0
    evaluate.phase = evaluate.total - reserve - after
    steps += _extend_ends(evaluate, h, settings)
    fills, fill_steps, fill_converged = _fill(evaluate, h, settings)
    evaluate.phase = evaluate.total
    before = set(_row_keys(evaluate.front()[0]))
    explored = explore(evaluate, dim, min(reserve, evaluate.total - evaluate.spent))
    X_all, F_all = evaluate.front()
    # the exploration's designs that joined the front are off the Pareto set in general
    new = np.array([key not in before for key in _row_keys(X_all)], bool)
    walk = _Walk((X_all[new] - lower) / evaluate.span, F_all[new], np.ones(int(new.sum()), bool))
    _descend(walk, evaluate, h, settings)
    steps += _extend_ends(evaluate, h, settings) + walk.steps + fill_steps
    refills, last_steps, last_converged = _fill(evaluate, h, settings)
    fills += refills
    steps += last_steps
    converged += walk.converged + fill_converged + last_converged
    X_all, F_all = evaluate.front()
    stats = PolishStats(starts=n_starts, fill_starts=fills, explored=explored, steps=steps,
                        converged=converged, evaluations=evaluate.spent, budget=evaluate.total,
                        wall_time=time.perf_counter() - started)
    return X_all, F_all, stats


def _extend_ends(evaluate: _Evaluator, h: np.ndarray, settings: PolishSettings) -> int:
    """Descend each objective alone from the front's point best in it; returns the steps."""
    steps = 0
    X_all, F_all = evaluate.front()
    for j in range(F_all.shape[1]):
        end = int(np.lexsort((*F_all[:, ::-1].T, F_all[:, j]))[0])
        walk = _Walk(((X_all[end] - evaluate.lower) / evaluate.span)[None],
                     F_all[end][None].copy(), np.ones(1, bool))
        _descend(walk, evaluate, h, settings, objective=j)
        steps += walk.steps
    return steps


def _fill(evaluate: _Evaluator, h: np.ndarray, settings: PolishSettings
          ) -> tuple[int, int, int]:
    """Fill the front's gaps up to the current phase's limit; returns the midpoints
    evaluated, the descent steps and the converged starts."""
    fills = steps = converged = 0
    for _ in range(_MAX_FILL_ROUNDS):
        if evaluate.spent >= min(evaluate.total, evaluate.phase):
            break
        X_all, F_all = evaluate.front()
        if len(F_all) > MAX_FILL_FRONT:
            break
        mids = _gap_midpoints(X_all, F_all, evaluate.lower, evaluate.span)
        mids = mids[:evaluate.fits(mids)]
        if not len(mids):
            break
        F, ok = evaluate(mids)
        fills += len(mids)
        # a midpoint that no point found dominates is kept as it is; a dominated one is
        # off the Pareto set and descends
        off = ok & dominated_by(F_all, np.where(ok[:, None], F, np.inf))
        walk = _Walk(mids[off], F[off], np.ones(int(off.sum()), bool))
        _descend(walk, evaluate, h, settings)
        steps, converged = steps + walk.steps, converged + walk.converged
    return fills, steps, converged


def _descend(walk: _Walk, evaluate: _Evaluator, h: np.ndarray, settings: PolishSettings,
             objective: int | None = None) -> None:
    """Steepest-descent steps of every active start, in lock-step batches.

    objective: descend this objective alone (the front's ends); None: all (Pareto descent).
    """
    dim = walk.x.shape[1]
    rows = slice(None) if objective is None else slice(objective, objective + 1)
    delta = settings.fd_step * h                         # (N,) difference steps
    cap = float(h.max())                                 # a step is at most one cell
    for _ in range(settings.iterations):
        idx = np.flatnonzero(walk.active)
        if idx.size == 0:
            return
        x = walk.x[idx]
        sign = np.where(x + delta <= 1.0, 1.0, -1.0)     # backward at the upper face
        probes = x[:, None, :] + np.eye(dim)[None] * (sign * delta)[:, None, :]
        fit = evaluate.fits(probes.reshape(-1, dim)) // dim
        if fit < idx.size:                               # the budget ends here
            walk.active[idx[fit:]] = False
            idx, x, sign, probes = idx[:fit], x[:fit], sign[:fit], probes[:fit]
            if idx.size == 0:
                return
        Fp, okp, _ = evaluate.probe(probes.reshape(-1, dim))
        m = Fp.shape[1]
        Fp, okp = Fp.reshape(idx.size, dim, m), okp.reshape(idx.size, dim)
        J = ((Fp - walk.f[idx][:, None, :]) / (sign * delta)[:, :, None]).transpose(0, 2, 1)
        formed = okp.all(axis=1)
        walk.active[idx[~formed]] = False
        idx, x, J = idx[formed], x[formed], J[formed]
        v = projected_descent(J[:, rows], x <= 0.0, x >= 1.0)
        norm = np.linalg.norm(v, axis=1)
        done = norm < settings.tolerance
        walk.converged += int(done.sum())
        walk.active[idx[done]] = False
        idx, x, J, v, norm = idx[~done], x[~done], J[~done], v[~done], norm[~done]
        t = np.minimum(1.0, cap / np.maximum(norm, np.finfo(float).tiny))
        searching = np.ones(idx.size, bool)
        floor = 0.1 * float(delta.min())
        for _ in range(_MAX_HALVINGS):
            s = np.flatnonzero(searching)
            if s.size == 0:
                break
            trial = np.clip(x[s] + t[s, None] * v[s], 0.0, 1.0)
            d = trial - x[s]
            short = np.linalg.norm(d, axis=1) < floor
            walk.active[idx[s[short]]] = False           # the step collapsed: stop there
            searching[s[short]] = False
            s, trial, d = s[~short], trial[~short], d[~short]
            fit = evaluate.fits(trial)
            if fit < s.size:
                walk.active[idx[s[fit:]]] = False
                searching[s[fit:]] = False
                s, trial, d = s[:fit], trial[:fit], d[:fit]
            if s.size == 0:
                break
            Ft, okt = evaluate(trial)
            f0 = walk.f[idx[s]]
            predicted = np.einsum('bij,bj->bi', J[s][:, rows], d)
            good = okt & np.all(Ft[:, rows] <= f0[:, rows] + settings.armijo_beta * predicted,
                                axis=1) & np.all(Ft[:, rows] <= f0[:, rows], axis=1)
            walk.x[idx[s[good]]] = trial[good]
            walk.f[idx[s[good]]] = Ft[good]
            walk.steps += int(good.sum())
            searching[s[good]] = False
            t[s[~good]] *= 0.5
        walk.active[idx[searching]] = False              # no step within the halvings


def _spread_order(F: np.ndarray, count: int | None = None) -> np.ndarray:
    """Farthest-point order of the rows of F in range-normalised objectives: its first
    `count` rows (all by default; each is chosen by the ones before it alone, so the first
    `count` are the same either way, and a large cell set costs count passes, not n)."""
    n = len(F)
    if n == 0:
        return np.arange(0)
    lo, hi = F.min(axis=0), F.max(axis=0)
    G = (F - lo) / np.where(hi > lo, hi - lo, 1.0)
    first = int(np.lexsort(G[:, ::-1].T)[0])
    order = [first]
    dist = np.linalg.norm(G - G[first], axis=1)
    taken = np.zeros(n, bool)
    taken[first] = True
    for _ in range((n if count is None else min(n, count)) - 1):
        nxt = int(np.argmax(np.where(taken, -1.0, dist)))
        order.append(nxt)
        taken[nxt] = True
        dist = np.minimum(dist, np.linalg.norm(G - G[nxt], axis=1))
    return np.array(order)


def _gap_midpoints(X: np.ndarray, F: np.ndarray, lower: np.ndarray,
                   span: np.ndarray) -> np.ndarray:
    """Normalised design midpoints of the longest gaps between neighbouring front points.

    In range-normalised objectives, a point's neighbour along objective j is the nearest
    point with a larger f_j (for two objectives: the next point of the sorted front), so a
    gap shows as a long edge even where the front beside it is dense. The edges longer than
    GAP_FLOOR are taken longest first, as many as there are front points.
    """
    n = F.shape[0]
    if n < 2:
        return np.zeros((0, X.shape[1]))
    lo, hi = F.min(axis=0), F.max(axis=0)
    G = (F - lo) / np.where(hi > lo, hi - lo, 1.0)
    near, length = _nearest_ahead(G)
    has = np.isfinite(length)
    # a pair found twice has one length (the distance is symmetric to the bit), so which
    # copy unique keeps does not matter
    pairs_arr = np.sort(np.c_[np.nonzero(has)[0], near[has]], axis=1)
    pairs_arr, first = np.unique(pairs_arr, axis=0, return_index=True)
    lengths_arr = length[has][first]
    keep = lengths_arr > GAP_FLOOR
    pairs_arr, lengths_arr = pairs_arr[keep], lengths_arr[keep]
    order = np.lexsort((pairs_arr[:, 1], pairs_arr[:, 0], -lengths_arr))[:n]
    x = (X - lower) / span
    mids = 0.5 * (x[pairs_arr[order, 0]] + x[pairs_arr[order, 1]])
    return mids[_unique_rows(mids, np.arange(len(mids)))]


@njit(cache=True)
def _nearest_ahead(G: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each row i and column j of G (n, m): the nearest row with a larger G[:, j] (the
    lowest index of equally near ones; 0 where there is none) and its distance (inf).

    Each pair's distance is computed once, for both rows; it is summed in column order,
    as numpy's norm sums fewer than 8 columns, so the lengths are numpy's too.
    """
    n, m = G.shape
    near = np.zeros((n, m), np.int64)
    length = np.full((n, m), np.inf)
    for i in range(n):
        for p in range(i + 1, n):     # every row meets the others in index order
            s = 0.0
            for k in range(m):
                t = G[i, k] - G[p, k]
                s += t * t
            d = np.sqrt(s)
            for j in range(m):
                if G[p, j] > G[i, j]:
                    if d < length[i, j]:
                        near[i, j], length[i, j] = p, d
                elif G[i, j] > G[p, j] and d < length[p, j]:
                    near[p, j], length[p, j] = i, d
    return near, length


def _row_keys(X: np.ndarray) -> list[bytes]:
    """One bytes key per row of X (exact float64 identity, as the cache's)."""
    return [row.tobytes() for row in np.ascontiguousarray(X, dtype=np.float64)]


def _unique_rows(X: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """The rows of X listed in `rows` with exact duplicates dropped (first kept), sorted."""
    if len(rows) == 0:
        return rows
    _, first = np.unique(X[rows], axis=0, return_index=True)
    return np.sort(rows[first])
