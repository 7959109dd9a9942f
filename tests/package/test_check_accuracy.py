"""bench/check_accuracy.py --tolerances: the drops it compares run under the tolerances it
names, and the integrator's own come back after."""
from __future__ import annotations

import argparse

import pytest

from support import bench_script


@pytest.fixture(scope='module')
def check_accuracy():
    return bench_script('check_accuracy')


def test_drops_run_under_the_named_tolerances_and_the_own_ones_come_back(check_accuracy):
    from lg_ros.model import DESIGN_V0, draw_designs, evaluate_designs, load_gear_params
    from lg_ros.model import drop
    params = load_gear_params().replace(V0=DESIGN_V0)
    designs = draw_designs(4, 5)
    own = (drop.TOL_DISPLACEMENT, drop.TOL_VELOCITY)
    before = check_accuracy.trials_per_drop(params, designs, 'two_mass', 'linear')
    with check_accuracy.step_tolerances(own[0] * 10, own[1] * 10):
        looser = check_accuracy.trials_per_drop(params, designs, 'two_mass', 'linear')
        loose_f1 = evaluate_designs(params, designs, 'two_mass', 'linear').objectives[:, 0]
    assert (drop.TOL_DISPLACEMENT, drop.TOL_VELOCITY) == own
    assert looser < 0.8 * before
    assert check_accuracy.trials_per_drop(params, designs, 'two_mass', 'linear') == before
    assert (evaluate_designs(params, designs, 'two_mass', 'linear').objectives[:, 0]
            != loose_f1).all()


@pytest.mark.parametrize('text', ['1e-7', '1e-7,x', '0,4e-4', '1e-7,-1'])
def test_a_malformed_pair_is_refused(check_accuracy, text):
    with pytest.raises(argparse.ArgumentTypeError):
        check_accuracy._tolerance_pair(text)
