"""evaluate_designs against the Radau reference on seeded random Table-3 designs.

Both models, all three tire laws; prints the worst error of each metric (relative, t_b in
seconds), where it occurred, and whether it passes the acceptance tolerances and the
regression guard of tests/model/test_accuracy.py. The suite runs a few such designs; this
script runs as many as asked (the acceptance: 50), which takes minutes of reference time.

With --tolerances it compares the same drops under other step tolerances of the
integrator (displacement in m, rate in m/s; its own are TOL_DISPLACEMENT and TOL_VELOCITY
of lg_ros.model.drop), the reference run once for all, and prints for each pair the share
of the guard that the worst error of each metric takes and the trial steps per drop of the
random designs: what looser tolerances would save, and what they would cost.

    .venv/bin/python bench/check_accuracy.py [--designs 50] [--seed 2026] [--processes 2]
    .venv/bin/python bench/check_accuracy.py --tolerances 1e-7,4e-4 2e-7,1e-3
"""
from __future__ import annotations

import argparse
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

# The reference and the comparison are test code (tests/support/), not part of lg_ros.
REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO), str(REPO / 'tests'), str(REPO / 'bench')]   # this checkout's lg_ros; tests/; bench/

from loadavg import load_tag  # noqa: E402  (bench/)


def _tolerance_pair(text: str) -> tuple[float, float]:
    try:
        displacement, velocity = (float(v) for v in text.split(','))
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected DISPLACEMENT,VELOCITY (m, m/s), got '
                                         f'{text!r}') from None
    if not (displacement > 0 and velocity > 0):
        raise argparse.ArgumentTypeError(f'tolerances must be positive, got {text!r}')
    return displacement, velocity


@contextmanager
def step_tolerances(displacement: float, velocity: float):
    """The integrator's step tolerances set to these for a while (lg_ros.model.drop reads
    its module constants at every call)."""
    from lg_ros.model import drop
    saved = drop.TOL_DISPLACEMENT, drop.TOL_VELOCITY
    drop.TOL_DISPLACEMENT, drop.TOL_VELOCITY = displacement, velocity
    try:
        yield
    finally:
        drop.TOL_DISPLACEMENT, drop.TOL_VELOCITY = saved


def trials_per_drop(params, designs, model: str, tire: str) -> float:
    """The mean trial steps of the designs' drops (every step tried, refinements included)."""
    from lg_ros.model import drop
    from lg_ros.model import integrator as core
    metrics = np.empty((len(designs), core.N_METRICS))
    status = np.empty(len(designs), dtype=np.int64)
    drop._run_batch(params, model, designs, tire, metrics, status)
    return float(metrics[:, core.M_TRIALS].mean())


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--designs', type=int, default=50)
    parser.add_argument('--seed', type=int, default=2026)
    parser.add_argument('--processes', type=int, default=2)
    parser.add_argument('--acceptance', action='store_true',
                        help="also the test's 18 acceptance designs (baseline, corners, optimum)")
    parser.add_argument('--tolerances', nargs='+', type=_tolerance_pair, metavar='DISP,VEL',
                        help='compare under these step tolerances (m, m/s) of the integrator')
    args = parser.parse_args()

    from support.accuracy_cases import GUARD, TOLERANCES, compare, random_designs, references
    from support.radau_reference import acceptance_designs
    from lg_ros.model import drop, load_gear_params
    gear = load_gear_params()
    randoms = random_designs(gear, args.designs, args.seed)
    designs = (acceptance_designs(gear) if args.acceptance else []) + randoms
    t0 = time.perf_counter()
    refs = references(designs, args.processes)
    wall = time.perf_counter() - t0
    times = [r.wall_seconds for r in refs]
    print(f'{len(designs)} designs x 2 models x 3 tire laws = {6 * len(designs)} drops, '
          f'seed {args.seed}; reference {wall:.0f} s wall, {np.mean(times):.2f} s per drop '
          f'(spread {np.min(times):.2f}-{np.max(times):.2f} s) {load_tag()}')
    own = (drop.TOL_DISPLACEMENT, drop.TOL_VELOCITY)
    failed = False
    for displacement, velocity in args.tolerances or [own]:
        with step_tolerances(displacement, velocity):
            worst, failures, _ = compare(designs, processes=args.processes, refs=refs)
            box, rows = randoms[0][1], np.array([row for _, _, row in randoms])
            trials = [trials_per_drop(box, rows, *case)
                      for case in (('flexible', 'hybrid'), ('two_mass', 'linear'))]
        mark = " (the integrator's)" if (displacement, velocity) == own else ''
        print(f'\nstep tolerances {displacement:g} m, {velocity:g} m/s{mark}: trial steps per '
              f'drop {trials[0]:.0f} flexible + hybrid, {trials[1]:.0f} two_mass + linear '
              f'({len(randoms)} random designs)')
        print(f'{"metric":<18}{"worst error":>14}{"tolerance":>11}{"guard":>9}{"of guard":>10}  at')
        for key, (error, case) in sorted(worst.items()):
            unit = ' s' if key == 'settling_time' else ''
            print(f'{key:<18}{error:>12.2e}{unit:>2}{TOLERANCES[key][0]:>11g}{GUARD[key]:>9g}'
                  f'{error / GUARD[key]:>10.2f}  {case}')
        for line in failures:
            print('FAIL', line)
        failed = failed or bool(failures)
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
