"""A batch's drops are handed to the threads as they come free: the answer must not depend
on which thread ran which drop, nor on where a drop sits in its batch."""
from __future__ import annotations

import numba
import numpy as np
import pytest

from lg_ros.model import GearParams, draw_designs, evaluate_designs


def test_batches_run_on_the_work_stealing_threading_layer(box_gear: GearParams) -> None:
    """requirements.txt installs TBB; without it numba falls back, silently, to a layer
    that gives each thread one fixed block of the batch."""
    evaluate_designs(box_gear, [box_gear.design])
    assert numba.threading_layer() == 'tbb'


@pytest.mark.parametrize('model, tire', [('flexible', 'hybrid'), ('two_mass', 'linear')])
def test_a_drop_is_the_same_wherever_it_sits_in_its_batch(box_gear: GearParams, model: str,
                                                          tire: str) -> None:
    rng = np.random.default_rng(7)
    designs = draw_designs(96, rng)
    order = rng.permutation(len(designs))
    whole = evaluate_designs(box_gear, designs, model, tire)
    shuffled = evaluate_designs(box_gear, designs[order], model, tire)
    alone = evaluate_designs(box_gear, designs[order[:5]], model, tire)
    assert whole.ok.all()
    np.testing.assert_array_equal(shuffled.objectives, whole.objectives[order])
    np.testing.assert_array_equal(alone.objectives, whole.objectives[order[:5]])
    for name, values in whole.metrics.items():
        np.testing.assert_array_equal(shuffled.metrics[name], values[order], err_msg=name)
