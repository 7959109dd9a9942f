"""Small dense linear algebra in a fixed order of operations.

numpy's products and numpy's and scipy's solvers call BLAS and LAPACK, whose kernels are
chosen at load time by the CPU and the environment (OpenBLAS reads OPENBLAS_CORETYPE), and
kernels sum in different orders. A gear's modes, and SCM's descent directions, would then
differ in their last bits between two processes on one machine: enough to move a drop's
peaks and an SCM run's decision at a cell edge. Here every sum runs in index order over
numpy's elementwise operations, each one IEEE-rounded, so the same inputs give the same
bits under any kernel. The matrices are a structure's few degrees of freedom or the KKT
systems of a few objectives, so the cost is negligible.
"""
from __future__ import annotations

import math

import numpy as np

JACOBI_SWEEPS = 60          # cyclic sweeps before eigh gives up (8 x 8 takes about 6)
JACOBI_RTOL = 1e-15         # an off-diagonal entry this small against its diagonal is zero,
JACOBI_FLOOR = 1e-19        # and so is one this small against the largest entry (a rigid mode)


class EigenError(ArithmeticError):
    """eigh's Jacobi iteration did not converge, or its m is not positive definite."""


def matmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a @ b, each entry summed over k in index order; b a vector (..., k) or a matrix
    (..., k, p), a (..., n, k), both with broadcast leading axes as numpy's matmul."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if b.ndim == 1:
        out = a[..., 0] * b[0]
        for k in range(1, b.shape[0]):
            out = out + a[..., k] * b[k]
        return out
    out = a[..., :, 0, None] * b[..., None, 0, :]
    for k in range(1, b.shape[-2]):
        out = out + a[..., :, k, None] * b[..., None, k, :]
    return out


def solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x with a x = b for a stack of square systems a (B, n, n) and right-hand sides
    b (B, n): Gaussian elimination with partial pivoting, in index order. A singular system
    gives non-finite entries in its row of x (no warning); the caller checks the residual."""
    a = np.array(a, dtype=float)
    x = np.array(b, dtype=float)
    batch, n = np.arange(a.shape[0]), a.shape[-1]
    with np.errstate(divide='ignore', invalid='ignore', over='ignore'):
        for j in range(n):
            pivot = j + np.argmax(np.abs(a[:, j:, j]), axis=1)
            a[batch, j], a[batch, pivot] = a[batch, pivot], a[batch, j].copy()
            x[batch, j], x[batch, pivot] = x[batch, pivot], x[batch, j].copy()
            for i in range(j + 1, n):
                factor = a[:, i, j] / a[:, j, j]
                a[:, i, j:] = a[:, i, j:] - factor[:, None] * a[:, j, j:]
                x[:, i] = x[:, i] - factor * x[:, j]
        for j in range(n - 1, -1, -1):
            entry = x[:, j]
            for k in range(j + 1, n):
                entry = entry - a[:, j, k] * x[:, k]
            x[:, j] = entry / a[:, j, j]
    return x


def _cholesky(m: np.ndarray) -> np.ndarray:
    """The lower-triangular L with L L^T = m (m symmetric positive definite)."""
    n = m.shape[0]
    low = np.zeros((n, n))
    for j in range(n):
        diagonal = m[j, j]
        for k in range(j):
            diagonal -= low[j, k] * low[j, k]
        if not diagonal > 0.0:
            raise EigenError('the mass matrix is not positive definite')
        low[j, j] = math.sqrt(diagonal)
        for i in range(j + 1, n):
            entry = m[i, j]
            for k in range(j):
                entry -= low[i, k] * low[j, k]
            low[i, j] = entry / low[j, j]
    return low


def _lower_inverse(low: np.ndarray) -> np.ndarray:
    """The inverse of a lower-triangular matrix, by forward substitution."""
    n = low.shape[0]
    inverse = np.zeros((n, n))
    for j in range(n):
        inverse[j, j] = 1.0 / low[j, j]
        for i in range(j + 1, n):
            entry = 0.0
            for k in range(j, i):
                entry -= low[i, k] * inverse[k, j]
            inverse[i, j] = entry / low[i, i]
    return inverse


def _rotate(s: np.ndarray, v: np.ndarray, p: int, q: int) -> None:
    """One Jacobi rotation J (Golub and Van Loan, sym.schur2): s <- J^T s J with s[p, q]
    zeroed, v <- v J."""
    tau = (s[q, q] - s[p, p]) / (2.0 * s[p, q])
    t = (1.0 if tau >= 0.0 else -1.0) / (abs(tau) + math.sqrt(1.0 + tau * tau))
    c = 1.0 / math.sqrt(1.0 + t * t)
    sn = t * c
    for matrix in (s, v):
        col_p, col_q = matrix[:, p].copy(), matrix[:, q].copy()
        matrix[:, p] = c * col_p - sn * col_q
        matrix[:, q] = sn * col_p + c * col_q
    row_p, row_q = s[p, :].copy(), s[q, :].copy()
    s[p, :] = c * row_p - sn * row_q
    s[q, :] = sn * row_p + c * row_q
    s[p, q] = s[q, p] = 0.0


def _negligible(s: np.ndarray, p: int, q: int, floor: float) -> bool:
    """s[p, q] is below JACOBI_RTOL of its diagonal, or below floor (for a null mode)."""
    return abs(s[p, q]) <= JACOBI_RTOL * math.sqrt(abs(s[p, p] * s[q, q])) + floor


def eigh(a: np.ndarray, m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The generalised symmetric eigenproblem a v = w m v (m positive definite), as
    scipy.linalg.eigh(a, m) gives it: w ascending and v m-orthonormal, each vector's entry
    of largest magnitude positive. Cyclic Jacobi on L^-1 a L^-T (m = L L^T), which keeps the
    small eigenvalues of a graded matrix to their own relative accuracy."""
    a = np.asarray(a, dtype=float)
    n = a.shape[0]
    inverse = _lower_inverse(_cholesky(np.asarray(m, dtype=float)))
    s = matmul(matmul(inverse, a), inverse.T)
    s = 0.5 * (s + s.T)
    v = np.eye(n)
    floor = JACOBI_FLOOR * np.abs(s).max()
    for _ in range(JACOBI_SWEEPS):
        rotated = False
        for p in range(n - 1):
            for q in range(p + 1, n):
                if not _negligible(s, p, q, floor):
                    _rotate(s, v, p, q)
                    rotated = True
        if not rotated:
            break
    else:
        raise EigenError(f'Jacobi did not converge in {JACOBI_SWEEPS} sweeps')
    order = np.argsort(np.diag(s), kind='stable')
    vectors = matmul(inverse.T, v[:, order])
    for j in range(n):
        if vectors[np.argmax(np.abs(vectors[:, j])), j] < 0.0:
            vectors[:, j] = -vectors[:, j]
    return np.diag(s)[order].copy(), vectors
