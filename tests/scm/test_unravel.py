import numpy as np
import pytest

from lg_ros.scm import PERIODIC, SINK, SINK_KIND, TRANSIENT, unravel


def test_hand_built_map():
    # 1 -> 2 -> 3 -> 2 (period-2 cycle {2, 3}); 4 -> 1 (transient, 2 steps from the cycle)
    # 5 -> 5 (fixed point); 6 -> 7 -> sink; 8 -> 6 (sink); 9 -> 42 (outside the set: sink)
    # 10 -> 4 (transient, 3 steps)
    cells = np.arange(1, 11)
    image = np.array([2, 3, 2, 1, 5, 7, SINK, 6, 42, 4])
    u = unravel(cells, image)
    kind = dict(zip(cells.tolist(), u.kind.tolist()))
    assert {c for c, k in kind.items() if k == PERIODIC} == {2, 3, 5}
    assert {c for c, k in kind.items() if k == TRANSIENT} == {1, 4, 10}
    assert {c for c, k in kind.items() if k == SINK_KIND} == {6, 7, 8, 9}
    np.testing.assert_array_equal(u.periodic, [2, 3, 5])
    g = dict(zip(cells.tolist(), u.group.tolist()))
    assert g[1] == g[2] == g[3] == g[4] == g[10] != g[5]
    assert g[6] == g[7] == g[8] == g[9] == 0
    assert u.n_groups == 2
    p = dict(zip(cells.tolist(), u.period.tolist()))
    assert p[2] == p[3] == p[1] == p[4] == 2 and p[5] == 1 and p[6] == 0
    s = dict(zip(cells.tolist(), u.step.tolist()))
    assert (s[2], s[3], s[5], s[1], s[4], s[10]) == (0, 0, 0, 1, 2, 3)
    assert (s[7], s[6], s[8], s[9]) == (1, 2, 3, 1)        # steps until leaving


def test_classification_does_not_depend_on_cell_labels():
    rng = np.random.default_rng(3)
    n = 300
    image = rng.integers(0, n + 20, size=n)                # some sink, some outside
    cells = np.arange(1, n + 1)
    u = unravel(cells, image)
    # relabel every cell by a permutation and check the same cells are periodic
    perm = rng.permutation(n) + 1
    new_of = dict(zip(cells.tolist(), perm.tolist()))
    new_img = np.array([new_of.get(int(i), 0) for i in image])
    order = np.argsort(perm)
    u2 = unravel(perm[order], new_img[order])
    periodic_old = {new_of[c] for c in u.periodic.tolist()}
    assert periodic_old == set(u2.periodic.tolist())
    # periodic cells are exactly those on a cycle of the functional graph
    on_cycle = set()
    succ = dict(zip(cells.tolist(), image.tolist()))
    for c in cells.tolist():
        x = c
        for _ in range(n + 1):
            x = succ.get(x, 0)
            if x == 0:
                break
        if x:
            y = succ[x]
            while y != x:
                y = succ[y]
            on_cycle.add(x)
    # close under the map: every cell on a cycle
    cyc = set()
    for c in on_cycle:
        y = c
        while True:
            cyc.add(y)
            y = succ[y]
            if y == c:
                break
    assert cyc == set(u.periodic.tolist())


def test_rejects_unsorted_cells():
    with pytest.raises(ValueError):
        unravel(np.array([2, 1]), np.array([1, 2]))
