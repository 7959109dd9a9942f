"""The cell space of one resolution (MODEL.md §10, Eq. 26-28) in normalised coordinates.

The box [0, 1]^N is divided into n_i cells per dimension. A cell has a 0-based integer
coordinate z (0 <= z_i < n_i; the paper's is z + 1) and a linear index
j = 1 + sum_i z_i * prod_{k<i} n_k (Eq. 28, first coordinate fastest). Index 0 is the sink
cell: everything outside the box.

Centres are computed as (z + 0.5) / n, always by this one formula, so a design reached by
two routes (a cell's centre, its neighbour's difference probe, its parent's centre) is the
same float64 vector and the evaluation cache recognises it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SINK = 0


@dataclass(frozen=True)
class CellGrid:
    """A uniform grid of `divisions[i]` cells along each normalised coordinate."""

    divisions: tuple[int, ...]

    def __post_init__(self) -> None:
        if not self.divisions or any(int(n) < 1 for n in self.divisions):
            raise ValueError(f'divisions must be positive integers, got {self.divisions}')

    @property
    def dim(self) -> int:
        return len(self.divisions)

    @property
    def n(self) -> np.ndarray:
        return np.asarray(self.divisions, dtype=np.int64)

    @property
    def size(self) -> int:
        """Number of regular cells (the sink excluded)."""
        return int(np.prod(self.n))

    @property
    def h(self) -> np.ndarray:
        """Cell size along each normalised coordinate."""
        return 1.0 / self.n

    @property
    def strides(self) -> np.ndarray:
        return np.concatenate(([1], np.cumprod(self.n)[:-1])).astype(np.int64)

    def refine(self, factor: int) -> 'CellGrid':
        return CellGrid(tuple(int(n) * factor for n in self.divisions))

    def index(self, z: np.ndarray) -> np.ndarray:
        """Linear index (>= 1) of integer coordinates z (..., N); SINK where z is outside."""
        z = np.asarray(z, dtype=np.int64)
        inside = np.all((z >= 0) & (z < self.n), axis=-1)
        j = 1 + (np.where(inside[..., None], z, 0) * self.strides).sum(axis=-1)
        return np.where(inside, j, SINK)

    def coords(self, j: np.ndarray) -> np.ndarray:
        """Integer coordinates (..., N) of linear indices j >= 1 (Eq. 28 inverted)."""
        j = np.asarray(j, dtype=np.int64)
        if np.any((j < 1) | (j > self.size)):
            raise ValueError('coords() needs regular cell indices 1..size (the sink has none)')
        return ((j[..., None] - 1) // self.strides) % self.n

    def centre(self, z: np.ndarray, offset: np.ndarray | float = 0.0) -> np.ndarray:
        """Normalised point (z + 0.5 + offset) / n: the centre, or a point offset in cell units."""
        return (np.asarray(z, dtype=np.int64) + (0.5 + np.asarray(offset, dtype=float))) / self.n

    def locate(self, x: np.ndarray) -> np.ndarray:
        """Linear index of the cell holding each normalised point x (..., N) (Eq. 27).

        Points outside [0, 1]^N map to SINK; the upper face x_i = 1 belongs to the last cell.
        """
        x = np.asarray(x, dtype=float)
        inside = np.all((x >= 0.0) & (x <= 1.0), axis=-1) & np.all(np.isfinite(x), axis=-1)
        z = np.minimum(np.floor(np.where(np.isfinite(x), x, 0.0) * self.n), self.n - 1)
        return np.where(inside, self.index(z.astype(np.int64)), SINK)

    def children(self, j: np.ndarray, factor: int) -> np.ndarray:
        """Sorted linear indices, on the grid refined by `factor`, of the children of cells j."""
        fine = self.refine(factor)
        offsets = np.stack(np.meshgrid(*[np.arange(factor)] * self.dim, indexing='ij'), -1)
        offsets = offsets.reshape(-1, self.dim)
        z = self.coords(np.asarray(j, dtype=np.int64))
        kids = z[:, None, :] * factor + offsets[None, :, :]
        return np.unique(fine.index(kids).ravel())
