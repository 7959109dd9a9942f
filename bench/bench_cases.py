"""What landing cases cost: the drop time of an SCM run over cs25's 3 cases against runs
over one case at the same settings.

Each run is `lg optimise`'s problem (GearProblem over the case file, the SCM config's
settings); the time counted is the evaluations' drop time, the wall time spent in
lg_ros.model.evaluate_conditions, per design evaluated (the runs' trajectories differ,
so their design counts do too). The 3-case run drops each design in every case in one
evaluation, one parallel batch per case; the issue's bound is a 3-case drop time per design
of at most 3.3x the 1-case run's (design_landing_weight), i.e. at most 10 % overhead.
Beside it the sum of the three 1-case runs' per-design times: what dropping the cases in
separate evaluations would cost. Rounds are interleaved; the minimum of each is kept.

First it prints, over 400 random designs of the Table-3 box (V0 = 6.5e-3 m^3, seed 0), the
range of each cs25 case's load factor and largest stroke: where the constraints bind.

usage: python bench/bench_cases.py [--config config/scm_quick.yaml] [--rounds 2]
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import yaml

from lg_ros.cases import load_cases
from lg_ros.gear_problem import GearProblem
from lg_ros.model import evaluate_conditions, load_gear_params
from lg_ros.scm import load_scm_config, optimise
from loadavg import load_tag  # bench/

REPO = Path(__file__).resolve().parents[1]
CS25 = REPO / 'config' / 'cases' / 'cs25.yaml'


def one_case_files(folder: Path) -> dict[str, Path]:
    """cs25's cases, each alone in a file of its own (as a limit case, without limits)."""
    doc = yaml.safe_load(CS25.read_text())
    out = {}
    for name, case in doc['cases'].items():
        alone = {k: v for k, v in case.items() if k != 'max_load_factor'} | {'role': 'limit'}
        out[name] = folder / f'{name}.yaml'
        out[name].write_text(yaml.safe_dump({'cases': {name: alone}}))
    return out


def constraint_ranges(samples: int = 400) -> None:
    """Each cs25 case's load factor and max stroke over random designs of the box."""
    import numpy as np

    from lg_ros.envelope import judge
    from lg_ros.model import draw_designs
    designs = draw_designs(samples, 0)
    cases = load_cases(CS25)
    gears = cases.gears(load_gear_params().replace(V0=6.5e-3))
    judged = judge(cases, gears, evaluate_conditions(gears, designs), 'flexible')
    print(f'{samples} random designs of the box, cs25 (s_max {gears[0].s_max:g} m):')
    for name, values in judged.per_case.items():
        n, stroke = values['load_factor'], values['max_stroke']
        print(f'  {name:24s} load factor {np.nanmin(n):.2f}-{np.nanmax(n):.2f}, max stroke '
              f'{np.nanmin(stroke):.3f}-{np.nanmax(stroke):.3f} m, '
              f'{int(np.isnan(n).sum())} failed')
    print(f'  feasible: {int(judged.feasible.sum())} of {samples}\n')


def run(config, cases_file: Path) -> dict:
    """One SCM run over `cases_file`: its designs, drops and drop time."""
    spent = [0.0]

    def timed(gears, designs, model, tire):
        started = time.perf_counter()
        try:
            return evaluate_conditions(gears, designs, model, tire)
        finally:
            spent[0] += time.perf_counter() - started
    cases = load_cases(cases_file)
    problem = GearProblem.from_baseline_drop(
        load_gear_params(config.gear_config), config.model, config.tire_model,
        gas_volume=config.gas_volume, cases=cases, evaluate_cases=timed)
    spent[0] = 0.0                             # the baseline's drops are not SCM's
    started = time.perf_counter()
    result = optimise(problem, **config.scm_kwargs())
    return {'designs': result.n_evaluations, 'cases': len(cases.cases),
            'drop_time': spent[0], 'wall': time.perf_counter() - started,
            'pareto': len(result.pareto_x)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--config', type=Path, default=REPO / 'config' / 'scm_quick.yaml')
    parser.add_argument('--rounds', type=int, default=2)
    args = parser.parse_args()
    config = load_scm_config(args.config)
    constraint_ranges()
    with tempfile.TemporaryDirectory() as folder:
        files = {'cs25 (3 cases)': CS25, **one_case_files(Path(folder))}
        best: dict[str, dict] = {}
        for round_ in range(args.rounds):
            for label, path in files.items():
                r = run(config, path)
                r['per_design'] = r['drop_time'] / r['designs']
                if label not in best or r['per_design'] < best[label]['per_design']:
                    best[label] = r
                print(f'round {round_ + 1} {label:24s} {r["designs"]:7d} designs '
                      f'{r["designs"] * r["cases"]:7d} drops  drop time {r["drop_time"]:7.2f} s '
                      f'({1e3 * r["per_design"]:.3f} ms/design)  wall {r["wall"]:6.1f} s  '
                      f'{load_tag()}', flush=True)
    three = best['cs25 (3 cases)']['per_design']
    one = best['design_landing_weight']['per_design']
    separate = sum(best[name]['per_design'] for name in files if name != 'cs25 (3 cases)')
    print(f'\n{args.config.name}, minimum over {args.rounds} rounds, drop time per design:')
    for label, r in best.items():
        print(f'  {label:24s} {1e3 * r["per_design"]:.3f} ms ({r["designs"]} designs, '
              f'{r["pareto"]} Pareto points)')
    print(f'3-case / 1-case (design_landing_weight): {three / one:.3f} (bound 3.3)')
    print(f'3-case / sum of the three 1-case runs: {three / separate:.3f} '
          f'(per-case overhead {100 * (three / separate - 1):+.1f} %)')


if __name__ == '__main__':
    main()
