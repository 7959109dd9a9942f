"""GearProblem: the adapter between the gear model and SCM."""
import subprocess
import sys

import numpy as np
import pytest

from lg_ros.errors import LgError
from lg_ros.model import DESIGN_LOWER, DESIGN_UPPER, DESIGN_V0, MODELS, TIRE_MODELS, load_gear_params
from lg_ros.gear_problem import GearProblem
from lg_ros.scm import Problem
from lg_ros.scm.config import _CHOICES


@pytest.fixture(scope='module')
def params():
    return load_gear_params()


def test_import_scm_does_not_import_the_model():
    code = ('import sys, lg_ros.scm; '
            'print(any(m.startswith("lg_ros.model") for m in sys.modules))')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == 'False'


def test_config_choices_match_the_model():
    assert tuple(_CHOICES['model']) == tuple(MODELS)
    assert tuple(_CHOICES['tire_model']) == tuple(TIRE_MODELS)


def test_bounds_normalisation_and_batch(params):
    p = GearProblem.from_baseline_drop(params)
    assert isinstance(p, Problem)
    np.testing.assert_array_equal(p.lower, DESIGN_LOWER)
    np.testing.assert_array_equal(p.upper, DESIGN_UPPER)
    assert p.params.V0 == DESIGN_V0 and p.baseline_params.V0 == params.V0
    # at the baseline's own gas volume the baseline design normalises to (1, -1, 1, 1)
    same = GearProblem.from_baseline_drop(params, gas_volume=params.V0)
    F, ok = same.evaluate(same.baseline_design[None])
    assert ok[0]
    np.testing.assert_allclose(F[0], [1.0, -1.0, 1.0, 1.0], rtol=1e-12)
    X = np.array([DESIGN_LOWER, DESIGN_UPPER, 0.5 * (DESIGN_LOWER + DESIGN_UPPER)])
    F, ok = p.evaluate(X)
    assert F.shape == (3, 4) and ok.all() and np.all(F[:, 1] < 0)
    d = p.describe(X)
    np.testing.assert_allclose(d['F1'] / p.scales[0], F[:, 0])
    assert np.all(d['efficiency'] > 0) and np.all(d['max_stroke'] > 0)


def test_failed_design_is_reported_failed(params):
    # on a 10 t gear the softest, least damped strut in the box bottoms out
    heavy = GearProblem.from_baseline_drop(params.replace(M=10000.0), gas_volume=params.V0)
    X = np.array([[1e6, 1e-3, 1e6, 2e4], heavy.baseline_design])
    F, ok = heavy.evaluate(X)
    assert list(ok) == [False, True] and np.all(np.isnan(F[0]))
    assert 'bottomed' in heavy.describe(X[:1])['error'][0]
    # a baseline that fails cannot normalise the objectives
    from lg_ros.errors import LgError
    with pytest.raises(LgError, match='baseline'):
        GearProblem.from_baseline_drop(params.replace(M=14000.0))


def test_bad_model_names_are_config_errors(params):
    from lg_ros.errors import ConfigError
    with pytest.raises(ConfigError, match='tire_model'):
        GearProblem.from_baseline_drop(params, tire_model='Hybrid')
    with pytest.raises(ConfigError, match='model'):
        GearProblem.from_baseline_drop(params, model='rigid')


def test_the_constructor_simulates_nothing_and_scm_does_not_export_it(params):
    import lg_ros.scm
    calls = []

    def counting(*args):
        calls.append(args)
        raise AssertionError('the constructor must not simulate')

    p = GearProblem(params, [2.0, -0.5, 4e7, 1.5], {'efficiency': 0.5},
                    evaluate_batch=counting)
    assert calls == [] and list(p.scales) == [2.0, 0.5, 4e7, 1.5]
    assert not hasattr(lg_ros.scm, 'GearProblem') and 'GearProblem' not in lg_ros.scm.__all__
    with pytest.raises(LgError, match='baseline objective'):
        GearProblem(params, [0.0, -0.5, 4e7, 1.5])


def test_a_problem_submits_only_with_a_background_evaluation(params):
    from lg_ros.deferred import Deferred
    from lg_ros.model import evaluate_designs
    sent = []

    def submit_batch(gear, designs, model, tire_model):
        sent.append(np.array(designs))
        return Deferred(lambda: evaluate_designs(gear, designs, model, tire_model))

    plain = GearProblem.from_baseline_drop(params)
    assert not hasattr(plain, 'submit')    # evaluated on demand: SCM has nothing to prefetch
    early = GearProblem.from_baseline_drop(params, submit_batch=submit_batch)
    X = np.array([DESIGN_LOWER, 0.5 * (DESIGN_LOWER + DESIGN_UPPER)])
    submitted = early.submit(X)
    assert len(sent) == 1 and np.array_equal(sent[0], X)
    F, ok = submitted.result()
    F_plain, ok_plain = plain.evaluate(X)
    assert np.array_equal(F, F_plain) and np.array_equal(ok, ok_plain)
    np.testing.assert_array_equal(early.describe(X)['F1'], plain.describe(X)['F1'])
    assert len(sent) == 1                  # describe found what the submit brought back
