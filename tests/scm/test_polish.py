import numpy as np
import pytest

from lg_ros.scm.polish import _nearest_ahead


@pytest.mark.parametrize('m', [2, 3, 4])
def test_nearest_ahead_matches_the_distance_matrix(m):
    rng = np.random.default_rng(m)
    G = rng.random((300, m)).round(1)           # ties in distance and in each column
    G[::13] = G[5]
    d = np.linalg.norm(G[:, None, :] - G[None], axis=2)
    near, length = _nearest_ahead(G)
    for j in range(m):
        ahead = np.where(G[None, :, j] > G[:, None, j], d, np.inf)
        np.testing.assert_array_equal(near[:, j], np.argmin(ahead, axis=1))
        np.testing.assert_array_equal(length[:, j], ahead.min(axis=1))
    assert np.isinf(length).any()
