"""evaluate_designs against the Radau reference on seeded random Table-3 designs.

Both models, all three tire laws; prints the worst error of each metric (relative, t_b in
seconds), where it occurred, and whether it passes the acceptance tolerances and the
regression guard of tests/model/test_accuracy.py. The suite runs a few such designs; this
script runs as many as asked (the acceptance: 50), which takes minutes of reference time.

    .venv/bin/python bench/check_accuracy.py [--designs 50] [--seed 2026] [--processes 2]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

# The reference and the comparison are test code (tests/support/), not part of lg_ros.
REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO), str(REPO / 'tests')]   # this checkout's lg_ros, not an installed one

from loadavg import load_tag  # noqa: E402  (bench/)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--designs', type=int, default=50)
    parser.add_argument('--seed', type=int, default=2026)
    parser.add_argument('--processes', type=int, default=2)
    parser.add_argument('--acceptance', action='store_true',
                        help="also the test's 18 acceptance designs (baseline, corners, optimum)")
    args = parser.parse_args()

    from support.accuracy_cases import GUARD, TOLERANCES, compare, random_designs
    from support.radau_reference import acceptance_designs
    from lg_ros.model import load_gear_params
    gear = load_gear_params()
    designs = random_designs(gear, args.designs, args.seed)
    if args.acceptance:
        designs = acceptance_designs(gear) + designs
    t0 = time.perf_counter()
    worst, failures, times = compare(designs, processes=args.processes)
    wall = time.perf_counter() - t0
    print(f'{len(designs)} designs x 2 models x 3 tire laws = {6 * len(designs)} drops, '
          f'seed {args.seed}; {wall:.0f} s wall, reference {np.mean(times):.2f} s per drop '
          f'(spread {np.min(times):.2f}-{np.max(times):.2f} s) '
          f'{load_tag()}')
    print(f'{"metric":<18}{"worst error":>14}{"tolerance":>11}{"guard":>9}  at')
    for key, (error, case) in sorted(worst.items()):
        unit = ' s' if key == 'settling_time' else ''
        print(f'{key:<18}{error:>12.2e}{unit:>2}{TOLERANCES[key][0]:>11g}{GUARD[key]:>9g}  {case}')
    for line in failures:
        print('FAIL', line)
    return 1 if failures else 0


if __name__ == '__main__':
    sys.exit(main())
