"""Accuracy against the tight-tolerance Radau reference (issue 2 acceptance, issue 9 guard).

Designs: the baseline, the 16 corners of the Table-3 box (V0 = 6.5e-3), the paper's optimum
and a few seeded random Table-3 designs; both models, all three tire laws, run on 2 worker
processes. Each metric must sit inside its acceptance tolerance and inside the regression
guard (0.2 %, t_b 0.005 s). bench/check_accuracy.py runs the same comparison on 50 random
designs. The reference is recomputed every run; nothing is cached or hard-coded.
"""
from __future__ import annotations

import numpy as np
import pytest

from lg_ros.model import simulate_drop

from support import accuracy_report as report
from support.accuracy_cases import compare, random_designs
from support.radau_reference import acceptance_designs

pytestmark = pytest.mark.heavy

RANDOM_DESIGNS = 2           # in the suite; the full 50 in bench/check_accuracy.py
RANDOM_SEED = 909


@pytest.fixture(scope='module')
def designs(baseline):
    return acceptance_designs(baseline) + random_designs(baseline, RANDOM_DESIGNS, RANDOM_SEED)


@pytest.mark.timeout(1800)     # 120 reference drops; minutes on a loaded 2-core machine
def test_evaluate_designs_matches_the_radau_reference(designs) -> None:
    worst, failures, _ = compare(designs, processes=2, record=report.record)
    assert len(worst) == 6
    assert not failures, '\n'.join(failures)


def test_simulate_drop_shares_the_core_exactly(baseline) -> None:
    from lg_ros.model import MODELS, PAPER_TIRE_MODELS, evaluate_designs
    chosen = [d for d in acceptance_designs(baseline)
              if d[0] in ('baseline', 'optimum', 'corner05-+-+')]
    checked = 0
    for name, params, design in chosen:
        for model in MODELS:
            for tire in PAPER_TIRE_MODELS:
                ev = evaluate_designs(params, [design], model, tire)
                r = simulate_drop(params, design, model, tire)
                assert r.ok == ev.ok[0]
                if r.ok:
                    assert np.array_equal(r.objectives, ev.objectives[0]), (name, model, tire)
                    assert all(np.array_equal(r.metrics[k], ev.metrics[k][0], equal_nan=True)
                               for k in r.metrics)
                checked += 1
    assert checked == 18
