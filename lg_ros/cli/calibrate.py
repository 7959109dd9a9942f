"""`lg calibrate`: fit a gear's unknown parameters to drop tests and predict the others.

    lg calibrate --gear config/gears/nasa_tmx3561.yaml \\
                 --tests config/drop_tests/nasa_tmx3561.yaml --train 1.22,1.83 \\
                 [--fit xi,gamma,...] [--bounds xi=0.5:0.9] [--model two_mass]
                 [--out calibrated.yaml] [--report DIR]

Prints the fitted values with their standard errors and correlations, every training
residual and every other test's prediction against its measurement. Exit codes: 0 done;
2 bad input (one line); 130 interrupted, after printing and writing the best fit so far.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import TextIO

INTERRUPTED = 130


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        'calibrate', help='fit a gear\'s unknown parameters to drop tests',
        description='Calibrate the parameters a gear file marks unknown (or --fit names) on '
                    'the drop tests named by --train, by weighted least squares, and predict '
                    'every other test. Ctrl-C keeps the best fit so far.')
    parser.add_argument('--gear', type=Path, required=True, help='gear file (ROS 2 parameters)')
    parser.add_argument('--tests', type=Path, required=True, help='drop-test file (YAML)')
    parser.add_argument('--fit', default=None, metavar='NAME,...',
                        help='parameters to fit (default: the gear file\'s unknown ones)')
    parser.add_argument('--train', default=None, metavar='TEST,...',
                        help='the tests to fit on, by name (default: every level test)')
    parser.add_argument('--bounds', default=None, metavar='NAME=LOW:HIGH,...',
                        help='fitting ranges beside or instead of the gear file\'s')
    parser.add_argument('--model', default='flexible', choices=('flexible', 'two_mass'),
                        help='gear model (default: flexible)')
    parser.add_argument('--starts', type=int, default=8,
                        help='least-squares starts: the file\'s values, then a Latin '
                             'hypercube over the ranges (default: 8)')
    parser.add_argument('--out', type=Path, default=None,
                        help='write the calibrated gear file here')
    parser.add_argument('--report', type=Path, default=None, metavar='DIR',
                        help='write the validation page (validation.md/.html, figures) here')
    parser.add_argument('--no-progress', action='store_true', help='no progress bar')
    parser.set_defaults(run=run)


def _names(text: str | None, flag: str) -> list[str] | None:
    from lg_ros.errors import ConfigError
    if text is None:
        return None
    names = [part.strip() for part in text.split(',')]
    if not all(names):
        raise ConfigError(f'{flag}: expected comma-separated names, got {text!r}')
    return names


def _bounds(text: str | None) -> dict[str, tuple[float, float]]:
    from lg_ros.errors import ConfigError
    from lg_ros.model.gear_file import parameter_range
    out = {}
    for item in _names(text, '--bounds') or []:
        name, sep, span = item.partition('=')
        low, colon, high = span.partition(':')
        try:
            values = [float(low), float(high)]
        except ValueError:
            values = None
        if not sep or not colon or values is None:
            raise ConfigError(f'--bounds: expected NAME=LOW:HIGH, got {item!r}')
        out[name.strip()] = parameter_range(name.strip(), values, '--bounds')
    return out


def print_calibration(calibration, out: TextIO | None = None) -> None:
    """The fitted values, their correlations, the residuals and the predictions, to out
    (sys.stdout as it is at the call: a default bound at import would keep whatever stream
    sys.stdout was then, a closed capture or an old redirect)."""
    import numpy as np

    out = sys.stdout if out is None else out

    from lg_ros.model.gear_keys import unit_of
    from lg_ros.report.validation import _prediction_rows
    print(f'calibrated on {", ".join(calibration.train)} ({calibration.model} model): '
          f'{calibration.evaluations} drops, {calibration.starts} starts, '
          f'cost {calibration.cost:.4g}', file=out)
    for note in calibration.notes:
        print(f'note: {note}', file=out)
    print(f'\n{"parameter":<22}{"value":>12}  {"std. error":>11}  unit', file=out)
    for name in calibration.names:
        error = calibration.standard_errors[name]
        shown = f'{error:11.3g}' if math.isfinite(error) else f'{"inf" if error > 0 else "n/a":>11}'
        print(f'{name:<22}{calibration.values[name]:12.5g}  {shown}  {unit_of(name)}',
              file=out)
    if len(calibration.names) > 1 and np.isfinite(calibration.correlations).all():
        print('\ncorrelations', file=out)
        for name, row in zip(calibration.names, calibration.correlations):
            print(f'{name:<22}' + ''.join(f'{c:8.2f}' for c in row), file=out)
    print(f'\n{"test":<8}{"role":<12}{"quantity":<24}{"measured":>22}{"model":>14}{"error":>10}',
          file=out)
    for row in _prediction_rows(calibration.predictions):
        test, role, quantity, measured, model, error = row
        print(f'{test:<8}{role:<12}{quantity:<24}{measured:>22}{model:>14}{error:>10}',
              file=out)


def run(args: argparse.Namespace) -> int:
    from lg_ros.calibrate import calibrate, calibrated_gear_text, load_drop_tests
    from lg_ros.errors import ConfigError
    from lg_ros.model import load_gear_file

    gear_file = load_gear_file(args.gear)
    tests = load_drop_tests(args.tests)
    if args.starts < 1:
        raise ConfigError(f'--starts must be >= 1, got {args.starts}')
    bar = None
    if not args.no_progress:
        from tqdm import tqdm
        bar = tqdm(desc='lg calibrate', unit='drop', file=sys.stderr, dynamic_ncols=True)
    try:
        calibration = calibrate(gear_file, tests, fit=_names(args.fit, '--fit'),
                                train=_names(args.train, '--train'), model=args.model,
                                bounds=_bounds(args.bounds), starts=args.starts,
                                progress=bar.update if bar is not None else None)
    finally:
        if bar is not None:
            bar.close()
    print_calibration(calibration)
    if args.out is not None:
        args.out.write_text(calibrated_gear_text(gear_file, calibration), encoding='utf-8')
        print(f'\ncalibrated gear: {args.out}')
    if args.report is not None:
        from lg_ros.report.validation import write_validation
        markdown, page = write_validation(calibration, args.report)
        print(f'validation: {markdown}\nvalidation: {page}')
    return INTERRUPTED if calibration.interrupted else 0
