"""bench/steps_in_time.py: its first passes are the batch's drops, cut at any end time."""
from __future__ import annotations

import numpy as np
import pytest

from support import bench_script


@pytest.fixture(scope='module')
def steps_in_time():
    return bench_script('steps_in_time')


@pytest.mark.parametrize('model, tire', [('flexible', 'hybrid'), ('two_mass', 'linear')])
def test_a_first_pass_to_tf_is_the_batch_drop_and_its_steps_grow_with_the_end_time(
        steps_in_time, model, tire):
    from lg_ros.model import DESIGN_V0, draw_designs, evaluate_designs, load_gear_params
    from lg_ros.model import integrator as core
    params = load_gear_params().replace(V0=DESIGN_V0)
    designs = draw_designs(6, 3)
    batch = evaluate_designs(params, designs, model, tire)
    for i, design in enumerate(designs):
        first = steps_in_time.FirstPass(params, model, tire, design)
        status, metrics = first.steps(params.Tf)
        assert status == core.OK
        # a drop not integrated again has only its first pass
        if not core.needs_refining(status, metrics):
            assert metrics[core.M_SETTLING] == batch.metrics['settling_time'][i]
            assert metrics[core.M_F1] == batch.objectives[i, 0]
        counts = [first.steps(t)[1][core.M_STEPS] for t in (0.1, 1.0, 2.5, params.Tf)]
        assert np.all(np.diff(counts) > 0), counts
        # cut at 1 s, the drop has the steps of the full one up to there: F1 so far is less
        assert first.steps(1.0)[1][core.M_F1] < metrics[core.M_F1]
