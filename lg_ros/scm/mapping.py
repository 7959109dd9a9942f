"""The one-step cell map C(z) of a batch of cells (MODEL.md §9-§10, Eq. 21-24).

For each cell: evaluate the centre, form the finite-difference Jacobian in normalised
coordinates, take the Fliege-Svaiter direction, and search the step by Armijo in lock-step
across the batch. Every stage evaluates all cells' designs in one call.

Choices (documented in the README, "Optimising offline"):
- The step follows the unit direction u = v/||v|| (Eq. 24 reads x + t v/||v||): the
  first trial moves one cell (t = max h) and t halves on failure. Once the trial point
  stays inside the starting cell the cell maps to itself whatever Armijo says, so that is
  the floor, and it costs no evaluation.
- Difference probes sit at fd_step cell widths from the centre. With fd_step = 1 they are
  the neighbouring cells' centres, which the cache serves for free. On a refined level
  a neighbour that is not itself being mapped is skipped when the opposite one is: the
  difference is then one-sided, so an isolated block of children costs no probes
  around it (about 2.7 drops per child for a 3^4 block otherwise).
- A cell on the box boundary represents the face: direction components that point out
  of the box are removed (the direction is recomputed with those coordinates held), the
  projected steepest descent on the face. Without it no Pareto set on a bound could be
  found (every boundary cell would walk along the face). A trial point outside the box
  still maps the cell to the sink.
- A cell whose centre fails, or whose Jacobian cannot be formed because probes fail on
  both sides, maps to the sink. A failed trial point fails the Armijo test.

Constraints (a constrained Problem) follow Deb's constraint-domination: a feasible point
beats every infeasible one, and of two infeasible points the one of smaller total
violation wins.
- A cell with a feasible centre descends its objectives as above, and a trial point is
  accepted only if it is feasible and passes Armijo: the descent stops at the constraint
  boundary, and a cell there maps to itself (a periodic cell on the constrained front).
- A cell with an infeasible centre descends its violation alone (steepest descent of the
  violation, projected on the box faces alike), and a trial point is accepted if it is
  feasible or lowers the violation by Armijo's rule: infeasible cells flow to the
  feasible region. One that cannot (a local minimum of the violation) maps to itself.
- Difference probes use the objectives and violation of infeasible designs too: they
  are evaluated, only not admissible as results.
- Unravelling is unchanged. An infeasible cell is never a Pareto candidate and is not
  subdivided (its centre counts as not ok in LevelCells and the cell set); nor is an
  infeasible design ever a point of the polished set.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from lg_ros.fixed_linalg import matmul
from lg_ros.scm.cells import SINK, CellGrid
from lg_ros.scm.descent import projected_descent

_MAX_HALVINGS = 40


@dataclass(frozen=True)
class MapSettings:
    fd_step: float = 1.0          # difference step, in cell widths of the current grid
    fd_scheme: str = 'central'    # 'central' or 'forward'
    armijo_beta: float = 1e-4


@dataclass
class CellMap:
    """The map of a batch of cells with what was learned on the way."""

    cells: np.ndarray      # (B,) linear indices
    image: np.ndarray      # (B,) C(z), SINK for cells leaving the box or failing
    f_centre: np.ndarray   # (B, m) objectives at the centres (nan where failed or infeasible)
    ok_centre: np.ndarray  # (B,) centre evaluated successfully, and feasible
    v_norm: np.ndarray     # (B,) ||v|| of the (projected) direction; nan where not formed
    step: np.ndarray       # (B,) accepted step length t; 0 for self-maps and sinks
    spread: np.ndarray     # (B, m) first-order half-range of each objective over the cell


def _to_design(x: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    return lower + x * (upper - lower)


def centre_designs(grid: CellGrid, cells: np.ndarray, lower: np.ndarray,
                   upper: np.ndarray) -> np.ndarray:
    """The designs at the centres of `cells`: the first thing `map_cells` evaluates."""
    return _to_design(grid.centre(grid.coords(np.asarray(cells, dtype=np.int64))), lower, upper)


def map_cells(grid: CellGrid, cells: np.ndarray, evaluate, lower: np.ndarray,
              upper: np.ndarray, settings: MapSettings,
              members: np.ndarray | None = None,
              on_probed: Callable[[], None] | None = None) -> CellMap:
    """C(z) for each cell in `cells` (linear indices on `grid`); `evaluate` is batched.

    `evaluate(X)` returns the objectives, the evaluated flags and the constraint
    violations (0 = feasible; all 0 for an unconstrained problem).
    `members` (sorted) are all the cells mapped at this level; see the module notes.
    `on_probed` is called once the difference probes are evaluated, before the directions
    are formed from them (the longest stretch without an evaluation).
    """
    cells = np.asarray(cells, dtype=np.int64)
    B, N = cells.size, grid.dim
    z = grid.coords(cells)
    x0 = grid.centre(z)
    F0, ok0, g0 = evaluate(_to_design(x0, lower, upper))
    infeasible = ok0 & (g0 > 0.0)
    constrained = bool(infeasible.any())
    if constrained:                      # the violation joins the differences as column m
        F0 = np.column_stack([F0, g0])
    m = F0.shape[1] - constrained

    J, ok_j = _jacobian(grid, z, F0, ok0, _with_violation(evaluate, constrained), lower,
                        upper, settings, members)
    if on_probed is not None:
        on_probed()
    if constrained:                      # an infeasible cell descends its violation alone
        J = np.where(infeasible[:, None, None], np.pad(J[:, m:], ((0, 0), (0, m - 1), (0, 0)),
                                                       mode='edge'), J[:, :m])
        F0 = F0[:, :m]
    v = _projected_direction(grid, z, J, ok_j)
    v_norm = np.linalg.norm(v, axis=1)
    grad_scale = np.maximum(np.abs(J).max(axis=(1, 2), initial=0.0), 1.0)
    moving = ok_j & (v_norm > 1e-12 * grad_scale)

    image = np.where(ok_j, cells, SINK)          # default: self-map, or sink if no Jacobian
    accepted = np.zeros(B)
    u = np.zeros((B, N))
    u[moving] = v[moving] / v_norm[moving, None]
    slope = np.einsum('bij,bj->bi', J, u)        # J u, the predicted decrease per unit step
    t = np.full(B, float(grid.h.max()))
    active = moving.copy()
    for _ in range(_MAX_HALVINGS):
        if not active.any():
            break
        trial = x0 + t[:, None] * u
        target = grid.locate(trial)
        leaves = active & (target == SINK)
        image[leaves] = SINK
        stays = active & (target == cells)       # floor: the image is the cell itself
        active &= ~(leaves | stays)
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        Ft, okt, gt = evaluate(_to_design(trial[idx], lower, upper))
        bound = F0[idx] + settings.armijo_beta * t[idx, None] * slope[idx]
        if constrained:
            feasible_t = okt & (gt <= 0.0)
            lowered = gt <= g0[idx] + settings.armijo_beta * t[idx] * slope[idx, 0]
            good = np.where(infeasible[idx], feasible_t | (okt & lowered),
                            feasible_t & np.all(Ft <= bound, axis=1))
        else:
            good = okt & (gt <= 0.0) & np.all(Ft <= bound, axis=1)
        image[idx[good]] = target[idx[good]]
        accepted[idx[good]] = t[idx[good]]
        active[idx[good]] = False
        t[active] *= 0.5
    ok0 = ok0 & ~infeasible
    f_centre = np.where(ok0[:, None], F0, np.nan)
    return CellMap(cells=cells, image=image, f_centre=f_centre, ok_centre=ok0,
                   v_norm=np.where(ok_j, v_norm, np.nan), step=accepted,
                   spread=0.5 * matmul(np.abs(J), grid.h))


def _with_violation(evaluate, constrained: bool):
    """`evaluate` for the differences: objectives with the violation as one more column
    where the batch is constrained, else the objectives alone."""
    def probe(X):
        F, ok, g = evaluate(X)
        return (np.column_stack([F, g]) if constrained else F), ok
    return probe


def _jacobian(grid, z, F0, ok0, evaluate, lower, upper, settings, members):
    """Finite-difference Jacobian (B, m, N) in normalised coordinates, and where it exists."""
    B, N = z.shape
    m = F0.shape[1]
    s = float(settings.fd_step)
    h = grid.h
    # probe points: +s and -s cell widths along each coordinate, where inside the box
    eye = np.eye(N)
    plus = grid.centre(z[:, None, :], s * eye[None])            # (B, N, N)
    minus = grid.centre(z[:, None, :], -s * eye[None])
    axis = np.arange(N)
    plus_in = plus[:, axis, axis] <= 1.0
    minus_in = minus[:, axis, axis] >= 0.0
    want_plus = plus_in
    want_minus = minus_in & ((settings.fd_scheme == 'central') | ~plus_in)
    if members is not None and s == 1.0:
        # probes are neighbours' centres: use only those mapped at this level anyway, one-
        # sided where just one is, so a refined block does not pay for probes around it
        step_int = np.eye(N, dtype=np.int64)[None]
        plus_member = np.isin(grid.index(z[:, None, :] + step_int), members)
        minus_member = np.isin(grid.index(z[:, None, :] - step_int), members)
        some = plus_member | minus_member
        want_plus = np.where(some, plus_member, want_plus)
        want_minus = np.where(some, minus_member, want_minus)
    ask_plus = want_plus & ok0[:, None]
    ask_minus = want_minus & ok0[:, None]
    points = np.concatenate([plus[ask_plus], minus[ask_minus]])
    Fp = np.full((B, N, m), np.nan)
    Fm = np.full((B, N, m), np.nan)
    okp = np.zeros((B, N), bool)
    okm = np.zeros((B, N), bool)
    if len(points):
        Fq, okq = evaluate(_to_design(points, lower, upper))
        n_plus = int(ask_plus.sum())
        Fp[ask_plus], okp[ask_plus] = Fq[:n_plus], okq[:n_plus]
        Fm[ask_minus], okm[ask_minus] = Fq[n_plus:], okq[n_plus:]
    # forward scheme: fall back to the backward probe only where the forward one is missing
    if settings.fd_scheme == 'forward':
        need = ~okp & minus_in & ok0[:, None] & ~ask_minus
        if need.any():
            Fq, okq = evaluate(_to_design(minus[need], lower, upper))
            Fm[need], okm[need] = Fq, okq
    step = s * h[None, :, None]                                  # (1, N, 1)
    d_central = (Fp - Fm) / (2 * step)
    d_plus = (Fp - F0[:, None, :]) / step
    d_minus = (F0[:, None, :] - Fm) / step
    both = (okp & okm)[..., None]
    if settings.fd_scheme == 'central':
        D = np.where(both, d_central, np.where(okp[..., None], d_plus, d_minus))
    else:
        D = np.where(okp[..., None], d_plus, d_minus)
    ok_j = ok0 & np.all(okp | okm, axis=1)
    D = np.where(ok_j[:, None, None], D, 0.0)
    return D.transpose(0, 2, 1), ok_j                            # (B, m, N)


def _projected_direction(grid, z, J, ok_j):
    """Fliege-Svaiter direction, with outward components held on boundary cells."""
    v = np.zeros((J.shape[0], J.shape[2]))
    if ok_j.any():
        v[ok_j] = projected_descent(J[ok_j], z[ok_j] == 0, z[ok_j] == grid.n - 1)
    return v
