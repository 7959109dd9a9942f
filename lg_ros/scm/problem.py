"""What SCM needs from a problem, and the evaluation cache that stands in front of it."""
from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Problem(Protocol):
    """A box-bounded multi-objective minimisation problem, evaluated in batches.

    `evaluate` gets a (B, N) array of designs inside [lower, upper] and returns the (B, m)
    objectives and a (B,) bool array: False marks a failed design, whose objective row is
    ignored. It is only ever called with whole batches, never design by design.
    A problem may also have a `fingerprint` string attribute naming everything that
    changes its answers; checkpoints refuse to resume a different problem.

    A constrained problem has `constrained = True`; its `evaluate` returns a third array,
    the (B,) total constraint violation of each design: 0 where it is feasible, > 0 (how
    far it is from feasible) where not. An infeasible design is not a failed one: its
    objectives are known, but it is never a Pareto point (see lg_ros.scm.mapping for how
    the descent treats it).

    A problem whose evaluations run elsewhere (other processes, other machines) may also
    have `submit(X)`: start evaluating X and return at once an object whose `result()`
    waits and gives what `evaluate(X)` would. SCM then has designs it will certainly need
    evaluated while it works out a batch's descent directions (`EvaluationCache.prefetch`).
    """

    lower: np.ndarray
    upper: np.ndarray

    def evaluate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...


def is_constrained(problem: Problem) -> bool:
    """Whether `problem` reports constraint violations (Problem.constrained)."""
    return bool(getattr(problem, 'constrained', False))


class EvaluationCache:
    """Exact-design memo in front of `problem.evaluate`: no design is evaluated twice.

    Keys are the bytes of the float64 design row, so only bit-identical designs hit.
    A constrained problem's violation is stored as one more column after the objectives
    (so a checkpoint keeps it); `evaluate` gives ok = evaluated and feasible, and
    `evaluate_with_violation` the objectives of every evaluated design with its violation.
    `lookups` counts rows asked for and `reached` the distinct designs among them; their
    difference is the number of cache hits. Designs preloaded from a checkpoint count as
    reached only once a lookup asks for them, so a resumed run, which replays the same
    sequence, reports the same counts at every step as an uninterrupted one (counting
    `size` instead would make hits negative while the replay is behind the checkpoint).
    """

    def __init__(self, problem: Problem, n_objectives: int | None = None,
                 on_batch: Callable[['EvaluationCache'], None] | None = None) -> None:
        self.problem = problem
        self.dim = int(np.asarray(problem.lower).size)
        self.m = n_objectives
        self.constrained = is_constrained(problem)
        self._index: dict[bytes, int] = {}
        # Objectives and ok flags of every stored design, row = its index entry, in buffers
        # that double when full: appending a batch costs its own rows, not the cache's.
        self._f = np.zeros((0, 0))
        self._ok = np.zeros(0, bool)
        self._latest: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._reached = np.zeros(0, bool)   # per stored design: asked for in this process
        self._unreached = 0                 # preloaded designs no lookup has asked for yet
        self.lookups = 0
        self.evaluated_here = 0      # designs this process passed to the problem
        self.first_batch_here = 0    # designs in this process's first problem batch
        self.batches = 0
        self.on_batch = on_batch
        self._prefetched: tuple[np.ndarray, object] | None = None   # (designs, submitted)

    @property
    def size(self) -> int:
        return len(self._index)

    @property
    def reached(self) -> int:
        """Distinct designs asked for so far (evaluated here or found in the preload)."""
        return self.size - self._unreached

    @property
    def hits(self) -> int:
        return self.lookups - self.reached

    def preload(self, X: np.ndarray, F: np.ndarray, ok: np.ndarray) -> None:
        """Fill the cache from a checkpoint (rows in their original evaluation order)."""
        if len(X):
            self._store(np.asarray(X, float), np.asarray(F, float), np.asarray(ok, bool),
                        reached=False)

    def latest_batch(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Designs, objectives and ok flags of the batch stored last (what `on_batch`
        announces)."""
        return self._latest

    def _store(self, X: np.ndarray, F: np.ndarray, ok: np.ndarray, reached: bool = True) -> None:
        if self.m is None:
            self.m = F.shape[1]
        base = self.size
        for i, row in enumerate(X):
            self._index[row.tobytes()] = base + i
        self._reached = np.concatenate([self._reached, np.full(self.size - base, reached)])
        if not reached:
            self._unreached += self.size - base
        self._f = _appended(self._f, base, F)
        self._ok = _appended(self._ok, base, ok)
        self._latest = (X, F, ok)

    def fresh_prefix(self, X: np.ndarray) -> np.ndarray:
        """For each i, how many distinct designs of X[:i + 1] a lookup would reach first.

        Counted against `reached`, not against what is stored, so a resumed run (whose
        preload is stored but not yet reached) gets the same answers as an unresumed one.
        """
        X = np.ascontiguousarray(X, dtype=np.float64)
        counted: set[bytes] = set()
        out = np.empty(len(X), dtype=np.int64)
        n = 0
        for i, row in enumerate(X):
            key = row.tobytes()
            if key not in counted:
                counted.add(key)
                j = self._index.get(key)
                n += j is None or not self._reached[j]
            out[i] = n
        return out

    def prefetch(self, X: np.ndarray) -> None:
        """Start evaluating the designs of X not stored yet, if the problem can do that in
        the background (`Problem.submit`); otherwise do nothing. Their results are stored
        before the next lookup, as not yet reached (like a checkpoint's), so every count
        stays what it would be without the prefetch, provided that a later lookup asks for
        each of them: the run's evaluation count is the number of designs stored. At most
        one prefetch is under way; a new one first stores the last."""
        submit = getattr(self.problem, 'submit', None)
        if submit is None:
            return
        self._collect_prefetch()
        X = np.ascontiguousarray(X, dtype=np.float64)
        Xn = self._unseen(X, [row.tobytes() for row in X])
        if len(Xn):
            self._prefetched = (Xn, submit(Xn.copy()))

    def _collect_prefetch(self) -> None:
        if self._prefetched is not None:
            Xn, submitted = self._prefetched
            self._prefetched = None
            self._add(Xn, *submitted.result(), reached=False)

    def evaluate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Objectives and ok flags of designs X (B, N); only unseen designs reach the problem.
        ok is False for a failed design and, in a constrained problem, an infeasible one."""
        F, ok, violation = self.evaluate_with_violation(X)
        if self.constrained:
            ok = ok & (violation <= 0.0)
        return F, ok

    def evaluate_with_violation(self, X: np.ndarray
                                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Objectives (B, m), evaluated flags and constraint violations (B,) of designs X
        (the violation is 0 throughout for an unconstrained problem)."""
        self._collect_prefetch()
        X = np.ascontiguousarray(X, dtype=np.float64)
        self.lookups += len(X)
        keys = [row.tobytes() for row in X]
        Xn = self._unseen(X, keys)
        if len(Xn):
            self._add(Xn, *self.problem.evaluate(Xn.copy()))
        rows = np.fromiter((self._index[k] for k in keys), dtype=np.int64, count=len(keys))
        if self._unreached:
            first_time = np.unique(rows[~self._reached[rows]])
            self._reached[first_time] = True
            self._unreached -= first_time.size
        F, ok = self._f[rows], self._ok[rows]
        if not self.constrained:
            return F, ok, np.zeros(len(rows))
        return F[:, :-1], ok, F[:, -1]

    def _unseen(self, X: np.ndarray, keys: list[bytes]) -> np.ndarray:
        """The rows of X not stored yet, each design once, in their first order."""
        new_rows: dict[bytes, int] = {}
        for i, key in enumerate(keys):
            if key not in self._index and key not in new_rows:
                new_rows[key] = i
        return X[list(new_rows.values())]

    def _add(self, Xn: np.ndarray, F, ok, violation=None, reached: bool = True) -> None:
        """Store what the problem returned for the new designs Xn: one problem batch."""
        F = np.asarray(F, dtype=float).reshape(len(Xn), -1)
        ok = np.asarray(ok, dtype=bool).reshape(len(Xn)) & np.all(np.isfinite(F), axis=1)
        if self.constrained:
            if violation is None:
                raise ValueError('a constrained problem must return (F, ok, violation)')
            g = np.asarray(violation, dtype=float).reshape(len(Xn))
            ok &= np.isfinite(g) & (g >= 0.0)
            F = np.column_stack([F, np.where(ok, g, np.nan)])
        if self.m is not None and F.shape[1] != self.m:
            raise ValueError(f'problem returned {F.shape[1]} objectives, expected {self.m}')
        self._store(Xn, F, ok, reached=reached)
        if not self.batches:
            self.first_batch_here = len(Xn)
        self.evaluated_here += len(Xn)
        self.batches += 1
        if self.on_batch is not None:
            self.on_batch(self)


def _appended(buffer: np.ndarray, used: int, rows: np.ndarray) -> np.ndarray:
    """`buffer` with `rows` written after its first `used` rows, reallocated at twice the
    size when they do not fit."""
    need = used + len(rows)
    if need > len(buffer) or buffer.shape[1:] != rows.shape[1:]:
        grown = np.empty((max(need, 2 * len(buffer)), *rows.shape[1:]), rows.dtype)
        if used:
            grown[:used] = buffer[:used]
        buffer = grown
    buffer[used:need] = rows
    return buffer
