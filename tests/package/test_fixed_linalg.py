"""lg_ros.fixed_linalg: numpy's and scipy's answers, in an order of operations no BLAS
kernel changes, so that a drop and an SCM step have the same bits in every process on one
machine."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from lg_ros import fixed_linalg
from lg_ros.model import load_gear_params
from lg_ros.scm.descent import pareto_descent
from lg_ros.model.structure import build_structure
from support import REPO, child_pythonpath

# Prints two digests: scipy's modes of the flexible gear, then lg_ros's drops and descents.
DIGESTS = '''
import hashlib, numpy as np, scipy.linalg
from lg_ros.model import (DESIGN_V0, draw_designs, evaluate_designs, load_gear_params,
                          simulate_drop)
from lg_ros.model.structure import build_structure
gear = load_gear_params().replace(V0=DESIGN_V0)
st = build_structure(gear, 'flexible')
scale = np.abs(st.stiffness).max() / np.abs(st.damping).max() / np.pi
modes = scipy.linalg.eigh(st.stiffness + st.damping * scale, st.mass)[1]
print(hashlib.sha256((modes.T @ st.stiffness @ modes).tobytes()).hexdigest())
drops = hashlib.sha256()
designs = draw_designs(8, 3)
for model, tire in (('flexible', 'hybrid'), ('two_mass', 'linear')):
    drops.update(evaluate_designs(gear, designs, model, tire).objectives.tobytes())
drops.update(np.asarray(simulate_drop(gear, designs[0]).objectives).tobytes())
from lg_ros.scm.descent import pareto_descent
for part in pareto_descent(np.random.default_rng(5).normal(size=(64, 4, 4))):
    drops.update(part.tobytes())
print(drops.hexdigest())
'''


def _digests(coretype: str) -> list[str]:
    env = dict(os.environ, PYTHONPATH=child_pythonpath(), OPENBLAS_CORETYPE=coretype)
    proc = subprocess.run([sys.executable, '-c', DIGESTS], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.split()


def _kernels() -> list[str]:
    """OpenBLAS kernels this CPU can run: Prescott (SSE3), Sandybridge (AVX), and Haswell
    where it has AVX2 (a kernel beyond the CPU would stop the process)."""
    flags = Path('/proc/cpuinfo').read_text() if Path('/proc/cpuinfo').exists() else ''
    return ['Prescott', 'Sandybridge'] + (['Haswell'] if ' avx2' in flags else [])


def test_drops_and_descents_have_the_same_bits_under_every_blas_kernel() -> None:
    scipys, ours = zip(*(_digests(kernel) for kernel in _kernels()))
    if len(set(scipys)) == 1:
        pytest.skip('these OpenBLAS kernels give scipy the same bits here')
    assert len(set(ours)) == 1, dict(zip(_kernels(), ours))


def _pencil(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    a, b = rng.normal(size=(n, n)), rng.normal(size=(n, n))
    return a + a.T, b @ b.T + n * np.eye(n)


@pytest.mark.parametrize('n, seed', [(2, 0), (5, 1), (8, 2), (8, 3)])
def test_eigh_gives_scipys_eigenpairs(n, seed) -> None:
    a, m = _pencil(n, seed)
    w, v = fixed_linalg.eigh(a, m)
    w_ref, v_ref = scipy.linalg.eigh(a, m)
    np.testing.assert_allclose(w, w_ref, rtol=1e-12, atol=1e-12 * np.abs(w_ref).max())
    signs = np.sign(v_ref[np.abs(v_ref).argmax(axis=0), range(n)])
    np.testing.assert_allclose(v, v_ref * signs, atol=1e-10 * np.abs(v_ref).max())
    np.testing.assert_allclose(v.T @ m @ v, np.eye(n), atol=1e-13)


def test_eigh_diagonalises_the_flexible_gear_with_its_two_rigid_modes() -> None:
    st = build_structure(load_gear_params(), 'flexible')
    w, v = fixed_linalg.eigh(st.stiffness, st.mass)
    np.testing.assert_allclose(v.T @ st.mass @ v, np.eye(st.n), atol=1e-13)
    modal_k = v.T @ st.stiffness @ v
    scale = np.abs(st.stiffness).max()
    assert np.abs(modal_k - np.diag(np.diag(modal_k))).max() < 1e-13 * scale
    assert np.all(np.diff(w) >= 0)
    assert np.abs(w[:2]).max() < 1e-15 * w[-1] and w[2] > 0   # the two bodies in flight


def test_matmul_is_the_product() -> None:
    rng = np.random.default_rng(7)
    a, b = rng.normal(size=(6, 4)), rng.normal(size=(4, 3))
    np.testing.assert_allclose(fixed_linalg.matmul(a, b), a @ b, rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(fixed_linalg.matmul(a, b[:, 0]), a @ b[:, 0], atol=1e-14)


def test_matmul_broadcasts_stacks_as_numpy_does() -> None:
    rng = np.random.default_rng(8)
    j = rng.normal(size=(5, 4, 3))
    np.testing.assert_allclose(fixed_linalg.matmul(j, j.transpose(0, 2, 1)),
                               j @ j.transpose(0, 2, 1), atol=1e-14)
    np.testing.assert_allclose(fixed_linalg.matmul(j, np.ones(3)), j @ np.ones(3), atol=1e-14)


def test_solve_solves_a_stack_and_marks_a_singular_system_non_finite() -> None:
    rng = np.random.default_rng(9)
    a, b = rng.normal(size=(6, 5, 5)), rng.normal(size=(6, 5))
    a[0, 0, 0] = 0.0    # needs a row exchange
    np.testing.assert_allclose(fixed_linalg.solve(a, b),
                               np.linalg.solve(a, b[..., None])[..., 0], rtol=1e-10, atol=1e-10)
    singular = np.ones((1, 3, 3))
    assert not np.isfinite(fixed_linalg.solve(singular, np.ones((1, 3)))).all()


def test_a_repeated_gradient_gives_the_descent_of_the_set_without_it() -> None:
    # the support with both copies has a singular KKT system and is dropped
    rng = np.random.default_rng(10)
    j = rng.normal(size=(40, 3, 4))
    repeated = np.concatenate([j, j[:, :1]], axis=1)
    v, lam = pareto_descent(j)
    v_repeated, lam_repeated = pareto_descent(repeated)
    np.testing.assert_allclose(v_repeated, v, atol=1e-12)
    np.testing.assert_allclose(lam_repeated[:, 0] + lam_repeated[:, 3], lam[:, 0], atol=1e-9)


def test_a_mass_matrix_that_is_not_positive_definite_is_refused() -> None:
    with pytest.raises(fixed_linalg.EigenError, match='positive definite'):
        fixed_linalg.eigh(np.eye(2), np.diag([1.0, -1.0]))
