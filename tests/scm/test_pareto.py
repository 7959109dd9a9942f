import numpy as np
import pytest

from lg_ros.scm import averaged_hausdorff, knee_set, non_dominated
from lg_ros.scm.pareto import dominated_by


def _brute(F):
    le = np.all(F[None] <= F[:, None], 2)
    lt = np.any(F[None] < F[:, None], 2)
    return np.flatnonzero(~np.any(le & lt, 1))


@pytest.mark.parametrize('n,m', [(600, 2), (700, 3), (900, 4)])
def test_non_dominated_matches_brute_force(n, m):
    rng = np.random.default_rng(n)
    F = rng.random((n, m))
    F[::7] = F[::7].round(1)      # ties
    F[::11] = F[3]                # duplicates
    np.testing.assert_array_equal(non_dominated(F), _brute(F))


@pytest.mark.parametrize('m', [2, 3, 4])
def test_a_known_front_merged_with_new_rows_matches_brute_force(m):
    rng = np.random.default_rng(m)
    F = rng.random((800, m)).round(2)
    front = F[non_dominated(F)]
    new = np.concatenate([rng.random((60, m)).round(2), front[::9], front[:5] - 0.01])
    U = np.concatenate([front, new])
    ok = rng.random(len(U)) > 0.05
    np.testing.assert_array_equal(non_dominated(U, known=len(front)), _brute(U))
    np.testing.assert_array_equal(non_dominated(U, ok, known=len(front)),
                                  np.flatnonzero(ok)[_brute(U[ok])])


@pytest.mark.parametrize('seed', range(4))
def test_dominated_by_matches_the_definition_pair_by_pair(seed):
    # Coarse integers give ties and duplicates; inf, -inf and NaN are what failed and
    # masked rows hold (NaN compares false, so it neither dominates nor is dominated).
    rng = np.random.default_rng(seed)
    m = seed + 1
    P = rng.integers(0, 4, (300, m)).astype(float)
    Q = rng.integers(0, 4, (200, m)).astype(float)
    for A in (P, Q):
        for value in (np.inf, -np.inf, np.nan):
            A[rng.random(A.shape) < 0.03] = value
    want = np.any(np.all(P[None] <= Q[:, None], 2) & np.any(P[None] < Q[:, None], 2), 1)
    np.testing.assert_array_equal(dominated_by(P, Q), want)
    assert want.any() and not want.all()
    assert dominated_by(P[:0], Q).tolist() == [False] * len(Q)
    assert dominated_by(P, Q[:0]).shape == (0,)


def test_failed_rows_are_never_pareto_and_dominate_nothing():
    F = np.array([[0.0, 0.0], [1.0, 2.0], [2.0, 1.0], [np.nan, 0.0]])
    ok = np.array([False, True, True, True])
    np.testing.assert_array_equal(non_dominated(F, ok), [1, 2])


def test_knee_set_on_a_hand_made_front():
    # a quarter circle front bulging towards the ideal point r_min = (0, 0): the point
    # nearest it is t = pi/4 (index 50), and the front is symmetric about it
    t = np.linspace(0, np.pi / 2, 101)
    F = np.c_[1 - np.cos(t), 1 - np.sin(t)]
    np.testing.assert_array_equal(knee_set(F, c=100, k=5), [48, 49, 50, 51, 52])
    np.testing.assert_array_equal(knee_set(F, c=100, k=1), [50])


def test_knee_set_small_fronts_and_exact_rings():
    F = np.array([[0.0, 1.0], [1.0, 0.0]])
    np.testing.assert_array_equal(knee_set(F, k=15), [0, 1])
    # points at exactly 1, 2, 3 Delta from r_min: k = 2 needs j = 2
    G = np.array([[0.0, 100.0], [100.0, 0.0], [1.0, 0.0], [0.0, 2.0], [3.0, 0.0]])
    delta = np.linalg.norm([100.0, 100.0]) / 100
    G[2:] *= delta
    np.testing.assert_array_equal(knee_set(G, c=100, k=2), [2, 3])


def test_knee_set_has_at_most_k_points_and_ties_are_reduced_the_same_way():
    # 40 designs share one objective vector (a slab), 30 others another, both next to
    # r_min; then a ring of 20 distinct points all at the same distance from r_min
    slab = np.tile([[0.0, 0.1, 0.2]], (40, 1))
    other = np.tile([[0.1, 0.0, 0.2]], (30, 1))
    ring = np.c_[0.5 * np.cos(np.linspace(0, 1.5, 20)), 0.5 * np.sin(np.linspace(0, 1.5, 20)),
                 np.full(20, 0.5)]
    F = np.concatenate([slab, other, ring, [[1.0, 1.0, 1.0]]])
    knee = knee_set(F, k=5)
    # one row per shared vector (its first), then three ring points: all at one distance
    # from r_min = (0, 0, 0.2), so ordered by their objectives, the smallest first
    ring_order = 70 + np.lexsort(ring[:, ::-1].T)
    np.testing.assert_array_equal(knee, np.sort([0, 40, *ring_order[:3]]))
    assert np.array_equal(knee_set(F, k=5), knee)
    assert len(knee_set(F, k=200)) == 1 + 1 + 20 + 1      # fewer distinct rows than k


def test_averaged_hausdorff():
    A = np.array([[0.0, 0.0], [1.0, 0.0]])
    R = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    # GD_2 = 0; IGD_2 = sqrt((0 + 0 + 1) / 3)
    assert averaged_hausdorff(A, R) == pytest.approx(np.sqrt(1 / 3))
    assert averaged_hausdorff(R, R) == 0.0
