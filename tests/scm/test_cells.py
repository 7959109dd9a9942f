import numpy as np

from lg_ros.scm import SINK, CellGrid


def test_index_coordinate_round_trip_and_eq28_order():
    grid = CellGrid((3, 4, 5))
    j = np.arange(1, grid.size + 1)
    z = grid.coords(j)
    np.testing.assert_array_equal(grid.index(z), j)
    np.testing.assert_array_equal(z[:4], [[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0]])
    np.testing.assert_array_equal(grid.coords(np.array([grid.size])), [[2, 3, 4]])


def test_centre_locates_back_to_its_cell_and_outside_is_sink():
    grid = CellGrid((10, 7))
    j = np.arange(1, grid.size + 1)
    np.testing.assert_array_equal(grid.locate(grid.centre(grid.coords(j))), j)
    x = np.array([[-1e-9, 0.5], [0.5, 1.0 + 1e-12], [np.nan, 0.5], [1.0, 1.0], [0.0, 0.0]])
    np.testing.assert_array_equal(grid.locate(x), [SINK, SINK, SINK, grid.size, 1])
    np.testing.assert_array_equal(grid.index(np.array([[10, 0], [0, -1]])), [SINK, SINK])


def test_cell_size_and_centre_formula():
    grid = CellGrid((4, 2))
    np.testing.assert_allclose(grid.h, [0.25, 0.5])
    np.testing.assert_allclose(grid.centre(np.array([1, 1])), [0.375, 0.75])


def test_children_tile_the_parent_and_the_middle_child_shares_its_centre():
    coarse = CellGrid((10, 10, 10, 10))
    fine = coarse.refine(3)
    parent = coarse.index(np.array([[2, 5, 0, 9]]))
    kids = coarse.children(parent, 3)
    assert kids.size == 81 and np.all(np.diff(kids) > 0)
    zk = fine.coords(kids)
    np.testing.assert_array_equal(zk.min(axis=0), [6, 15, 0, 27])
    np.testing.assert_array_equal(zk.max(axis=0), [8, 17, 2, 29])
    # bit-identical centres, so the evaluation cache reuses the parent's design
    middle = fine.centre(np.array([7, 16, 1, 28]))
    assert np.array_equal(middle, coarse.centre(coarse.coords(parent))[0])
