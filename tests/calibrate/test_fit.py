"""lg_ros.calibrate: a fit recovers parameters the drops were made with, and predicts the
tests it did not see; its inputs are checked."""
from __future__ import annotations

import math

import numpy as np
import pytest

from lg_ros.calibrate import DropTest, DropTests, Measurement, calibrate, calibrated_gear_text
from lg_ros.calibrate.drop_tests import gear_in_condition
from lg_ros.errors import ConfigError
from lg_ros.model import GearFile, evaluate_gears, load_gear_file
from lg_ros.model.gear_file import gear_file_from_document
from lg_ros.yaml_files import parse_yaml

from support import REPO

NASA_GEAR = REPO / 'config' / 'gears' / 'nasa_tmx3561.yaml'
TRUTH = {'xi': 0.83, 'gamma': 1.23, 'honeycomb_stiffness': 3.0e6}
QUANTITIES = ('max_stroke', 'peak_acceleration', 'peak_tire_force', 'lift_zero_time')


@pytest.fixture(scope='module')
def gear_file() -> GearFile:
    return load_gear_file(NASA_GEAR)


@pytest.fixture(scope='module')
def made_up_tests(gear_file: GearFile) -> DropTests:
    """Drops of the NASA gear at TRUTH, measured exactly (1 % uncertainties)."""
    truth = gear_file.params.replace(**TRUTH)
    speeds = (1.2, 1.5, 1.8)
    plain = [DropTest(f'{v:g}', v, 1490.0, 'honeycomb') for v in speeds]
    ev = evaluate_gears([gear_in_condition(truth, t) for t in plain], 'two_mass')
    assert ev.ok.all()
    return DropTests(tuple(
        DropTest(t.name, t.sink_speed, t.mass, t.lift, measured=tuple(
            Measurement(q, float(ev.metrics[q][i]), 0.01 * float(ev.metrics[q][i]))
            for q in QUANTITIES)) for i, t in enumerate(plain)))


@pytest.fixture(scope='module')
def fitted(gear_file, made_up_tests):
    return calibrate(gear_file, made_up_tests, fit=list(TRUTH), train=['1.2', '1.8'],
                     model='two_mass', starts=2)


def test_the_fit_recovers_the_parameters_and_predicts_the_untrained_test(fitted) -> None:
    for name, value in TRUTH.items():
        assert fitted.values[name] == pytest.approx(value, rel=2e-3), name
        assert 0 < fitted.standard_errors[name] < math.inf
    assert fitted.cost < 1e-4 and not fitted.interrupted
    middle, = [p for p in fitted.predictions if not p.trained]
    assert middle.test.name == '1.5' and middle.ok
    for m in middle.test.measured:
        assert middle.model[m.name] == pytest.approx(m.value, rel=2e-3), m.name
    assert np.allclose(np.diag(fitted.correlations), 1.0)
    assert fitted.evaluations > 0 and fitted.starts == 2


def test_the_calibrated_file_reads_back_to_the_fit_and_says_so(gear_file, fitted) -> None:
    text = calibrated_gear_text(gear_file, fitted)
    again = gear_file_from_document(parse_yaml(text, 'x'), 'x', text)
    assert again.params == fitted.gear
    assert again.calibration['fitted'] == list(TRUTH)
    assert again.calibration['trained_on'] == ['1.2', '1.8']
    assert again.unknown == gear_file.unknown
    for name in TRUTH:
        line, = [l for l in text.splitlines() if l.startswith(f'    {name}:')]
        assert 'fitted by lg calibrate' in line and 'tests 1.2, 1.8' in line
    # calibrating the calibrated file again replaces the record instead of adding one
    assert calibrated_gear_text(again, fitted).count('calibration:') == 1


def test_bad_requests_name_what_is_wrong(gear_file, made_up_tests) -> None:
    for kwargs, match in ((dict(fit=['wing_span']), 'wing_span: unknown gear parameter'),
                          (dict(fit=['tire_model']), 'cannot be fitted'),
                          (dict(fit=['Tf']), 'not fittable'),
                          (dict(fit=['k_stop']), 'no range to fit it in'),
                          (dict(fit=['xi', 'xi']), 'twice'),
                          (dict(train=[]), 'training set is empty'),
                          (dict(train=['9.99']), 'no such drop test'),
                          (dict(model='rigid'), 'model must be one of')):
        with pytest.raises(ConfigError, match=match):
            calibrate(gear_file, made_up_tests, **kwargs)
    nothing = GearFile(gear_file.params)
    with pytest.raises(ConfigError, match='marks no unknown parameters'):
        calibrate(nothing, made_up_tests)


def test_the_fit_prints_to_the_stdout_of_the_call_not_of_the_import(fitted, capsys) -> None:
    """lg calibrate's table goes to sys.stdout as it is when printed: a module first imported
    under another stream (a test's capture, a library user's redirect) must not keep it."""
    import contextlib
    import importlib
    import io

    import lg_ros.cli.calibrate
    with contextlib.redirect_stdout(io.StringIO()) as stream_at_import:
        module = importlib.reload(lg_ros.cli.calibrate)
    stream_at_import.close()
    module.print_calibration(fitted)
    assert capsys.readouterr().out.startswith('calibrated on 1.2, 1.8 (two_mass model)')
