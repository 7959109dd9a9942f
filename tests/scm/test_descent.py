import numpy as np
import pytest
from scipy.optimize import minimize

from lg_ros.scm import pareto_descent


def test_single_objective_is_steepest_descent():
    g = np.array([[3.0, -4.0, 0.5]])
    v, lam = pareto_descent(g)
    np.testing.assert_allclose(v, -g[0])
    np.testing.assert_allclose(lam, [1.0])


def test_exactly_opposed_gradients_give_zero_direction():
    g = np.array([1.0, 2.0, -0.5])
    v, lam = pareto_descent(np.stack([g, -g]))
    np.testing.assert_allclose(v, 0.0, atol=1e-14)
    np.testing.assert_allclose(lam, [0.5, 0.5])


def test_parallel_gradients_pick_the_shorter_one():
    v, lam = pareto_descent(np.array([[2.0, 0.0], [5.0, 0.0]]))
    np.testing.assert_allclose(v, [-2.0, 0.0])
    np.testing.assert_allclose(lam, [1.0, 0.0])


def _slsqp(J):
    m = J.shape[0]
    res = minimize(lambda l: 0.5 * np.sum((J.T @ l) ** 2), np.full(m, 1 / m),
                   jac=lambda l: J @ (J.T @ l), method='SLSQP', bounds=[(0, None)] * m,
                   constraints=[{'type': 'eq', 'fun': lambda l: l.sum() - 1}],
                   options={'ftol': 1e-15, 'maxiter': 500})
    return res.x


@pytest.mark.parametrize('m,n', [(2, 2), (2, 4), (3, 2), (3, 4), (4, 4), (4, 2), (5, 3)])
def test_matches_a_brute_force_qp_on_random_jacobians(m, n):
    rng = np.random.default_rng(100 * m + n)
    J = rng.normal(size=(200, m, n))
    J[::3] *= rng.uniform(0.01, 100, size=(len(J[::3]), m, 1))    # badly scaled objectives
    v, lam = pareto_descent(J)
    assert np.all(lam >= -1e-12) and np.allclose(lam.sum(axis=1), 1.0)
    for b in range(len(J)):
        ref = _slsqp(J[b])
        qp = 0.5 * np.sum((J[b].T @ lam[b]) ** 2)
        qp_ref = 0.5 * np.sum((J[b].T @ ref) ** 2)
        # exact active-set solution: never worse than SLSQP (which stops at its tolerance)
        assert qp <= qp_ref * (1 + 1e-9) + 1e-14
        # and a certificate of global optimality (KKT of the convex QP): with mu = ||v||^2,
        # (J J^T lam)_j >= mu for every objective, with equality where lam_j > 0
        g = J[b] @ (J[b].T @ lam[b])
        mu = lam[b] @ g
        tol = 1e-9 * np.abs(J[b]).max() ** 2
        assert np.all(g >= mu - tol)
        assert np.all(np.abs(g - mu)[lam[b] > 1e-9] <= tol)
        np.testing.assert_allclose(v[b], -J[b].T @ lam[b], atol=1e-12)
        # Fliege-Svaiter: J v <= -||v||^2, each objective decreases along v
        assert np.all(J[b] @ v[b] <= -np.dot(v[b], v[b]) * (1 - 1e-8) + 1e-11 * np.abs(J[b]).max() ** 2)


def test_batched_equals_single():
    rng = np.random.default_rng(7)
    J = rng.normal(size=(5, 3, 4))
    vb, lb = pareto_descent(J)
    for b in range(5):
        v, lam = pareto_descent(J[b])
        np.testing.assert_allclose(v, vb[b])
        np.testing.assert_allclose(lam, lb[b])


def test_critical_point_when_zero_is_in_the_hull():
    # three gradients around the origin in the plane: 0 is inside their convex hull
    J = np.array([[1.0, 0.0], [-0.5, 0.8], [-0.5, -0.8]])
    v, lam = pareto_descent(J)
    np.testing.assert_allclose(v, 0.0, atol=1e-12)
