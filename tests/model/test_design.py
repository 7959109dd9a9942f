"""The Table-3 design box and per-design validation."""
from __future__ import annotations

import numpy as np
import pytest

from lg_ros.errors import DesignError
from lg_ros.model import (DESIGN_LOWER, DESIGN_NAMES, DESIGN_UPPER, DESIGN_V0, PAPER_OPTIMUM,
                          draw_designs, parse_design, validate_designs)


def test_table_3_box() -> None:
    assert DESIGN_NAMES == ('P0', 'A0', 'k2', 'c2')
    assert DESIGN_LOWER.tolist() == [1e6, 5e-4, 1e6, 2e4]
    assert DESIGN_UPPER.tolist() == [5e6, 1e-3, 5e6, 5e4]
    assert DESIGN_V0 == 6.5e-3
    assert validate_designs([PAPER_OPTIMUM]) == ['']


def test_one_error_per_design() -> None:
    errors = validate_designs([DESIGN_LOWER, [np.nan, 5e-4, 1e6, 2e4], [1e6, 5e-4, 1e6],
                               [1e6, -5e-4, 1e6, 2e4], [6e6, 5e-4, 1e6, 2e4], 'abcd',
                               DESIGN_UPPER])
    assert errors[0] == errors[-1] == ''
    assert 'P0 = nan is not finite' in errors[1]
    assert 'got shape (3,)' in errors[2]
    assert 'A0 = -0.0005 must be positive' in errors[3]
    assert 'P0 = 6e+06 Pa is outside [1e+06, 5e+06]' in errors[4]
    assert errors[5]
    assert validate_designs([[6e6, 5e-4, 1e6, 2e4]], bounded=False) == ['']
    assert validate_designs([[6e6, 5e-4, 1e6, 2e4]], upper=[1e7, 1, 1e7, 1e5]) == ['']
    assert validate_designs(np.zeros((2, 3)))[0].startswith('design must have 4 values')
    assert validate_designs(np.array(PAPER_OPTIMUM)) == ['']      # one design, flat
    assert validate_designs(np.zeros((2, 2, 4)))[0].startswith('designs must be a (B, 4)')


@pytest.mark.parametrize('text', ['1,2,3', '1,2,3,x', '1,2,3,-4', 'nan,1,1,1', ''])
def test_parse_design_errors(text: str) -> None:
    with pytest.raises(DesignError):
        parse_design(text)


def test_parse_design() -> None:
    assert parse_design(' 1.13e6, 5.17e-4,1.13e6 ,2.7e4').tolist() == PAPER_OPTIMUM.tolist()


def test_drawn_designs_fill_their_box_and_a_seed_names_the_same_ones() -> None:
    designs = draw_designs(2000, 3)
    assert designs.shape == (2000, 4)
    assert validate_designs(designs) == [''] * 2000
    span = DESIGN_UPPER - DESIGN_LOWER   # each variable's whole range is drawn, not a corner
    assert ((designs.min(axis=0) - DESIGN_LOWER) / span < 0.01).all()
    assert ((DESIGN_UPPER - designs.max(axis=0)) / span < 0.01).all()
    np.testing.assert_array_equal(draw_designs(2000, np.random.default_rng(3)), designs)
    assert not np.array_equal(draw_designs(2000, 4), designs)
    rng = np.random.default_rng(3)            # a Generator goes on where its last draw ended
    np.testing.assert_array_equal(np.vstack([draw_designs(1000, rng), draw_designs(1000, rng)]),
                                  designs)
    lower, upper = [2e6, 6e-4, 2e6, 3e4], [3e6, 7e-4, 3e6, 4e4]
    assert validate_designs(draw_designs(500, 3, lower, upper), lower, upper) == [''] * 500
