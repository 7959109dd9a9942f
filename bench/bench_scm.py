"""SCM against pymoo's NSGA-II with the same number of evaluations, side by side.

Problems: ZDT1 (3 variables), DTLZ2 (3 objectives, 4 variables) and the gear at the quick
settings (config/scm_quick.yaml). For each: IGD and hypervolume (pymoo indicators), the
number of Pareto points and the wall time. The analytic problems use pymoo's true fronts;
the gear has none, so its IGD reference is the non-dominated union of both methods' points
and its hypervolume reference point is 1.1 x the union's nadir (objectives / |baseline|).

usage: python bench/bench_scm.py [--skip-gear]
"""
from __future__ import annotations

import argparse
import time

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.core.problem import Problem as PymooProblem
from pymoo.indicators.hv import HV
from pymoo.indicators.igd import IGD
from pymoo.optimize import minimize
from pymoo.problems import get_problem
from pymoo.util.ref_dirs import get_reference_directions

from lg_ros.scm import non_dominated, optimise


class _Analytic:
    """A pymoo problem seen through the lg_ros.scm Problem protocol."""

    def __init__(self, problem) -> None:
        self.problem = problem
        self.lower, self.upper = problem.xl.astype(float), problem.xu.astype(float)

    def evaluate(self, X):
        return self.problem.evaluate(X), np.ones(len(X), bool)


class _AsPymoo(PymooProblem):
    """An lg_ros.scm Problem for pymoo: failed designs become violated constraints."""

    def __init__(self, problem, n_obj: int) -> None:
        super().__init__(n_var=problem.lower.size, n_obj=n_obj, n_ieq_constr=1,
                         xl=problem.lower, xu=problem.upper)
        self.inner = problem

    def _evaluate(self, X, out, *args, **kwargs):
        F, ok = self.inner.evaluate(np.asarray(X, float))
        out['F'] = np.where(ok[:, None], F, 1e3)
        out['G'] = np.where(ok, -1.0, 1.0)[:, None]


def _nsga2(problem, n_obj: int, n_eval: int, pop: int = 100):
    start = time.perf_counter()
    res = minimize(_AsPymoo(problem, n_obj), NSGA2(pop_size=min(pop, max(n_eval // 10, 8))),
                   ('n_eval', n_eval), seed=1, verbose=False)
    F = np.atleast_2d(res.F) if res.F is not None else np.zeros((0, n_obj))
    n = res.algorithm.evaluator.n_eval
    return F[non_dominated(F)], n, time.perf_counter() - start


def _scm(problem, **kwargs):
    r = optimise(problem, **kwargs)
    return r.pareto_f, r.n_evaluations, r.wall_time


def _row(name, method, F, n_eval, wall, front, ref_point):
    igd = IGD(front)(F) if len(F) else float('inf')
    hv = HV(ref_point=ref_point)(F) if len(F) else 0.0
    print(f'{name:12s} {method:8s} {n_eval:9d} {igd:10.4f} {hv:12.5g} {len(F):8d} {wall:9.1f}')


def _header():
    print(f'{"problem":12s} {"method":8s} {"evals":>9s} {"IGD":>10s} {"HV":>12s} '
          f'{"points":>8s} {"wall [s]":>9s}')


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--skip-gear', action='store_true', help='analytic problems only')
    args = parser.parse_args()
    _header()
    cases = [
        ('ZDT1 n=3', get_problem('zdt1', n_var=3), dict(divisions=10, levels=1),
         lambda p: p.pareto_front(n_pareto_points=2000), np.array([1.1, 1.1])),
        ('DTLZ2 3x4', get_problem('dtlz2', n_var=4, n_obj=3), dict(divisions=10, levels=1),
         lambda p: p.pareto_front(get_reference_directions('das-dennis', 3, n_partitions=60)),
         np.array([1.1, 1.1, 1.1])),
    ]
    for name, pm, settings, front_of, ref in cases:
        problem = _Analytic(pm)
        F_scm, n_scm, t_scm = _scm(problem, **settings)
        F_ga, n_ga, t_ga = _nsga2(problem, pm.n_obj, n_scm)
        front = front_of(pm)
        _row(name, 'SCM', F_scm, n_scm, t_scm, front, ref)
        _row(name, 'NSGA-II', F_ga, n_ga, t_ga, front, ref)
    if not args.skip_gear:
        from lg_ros.gear_problem import GearProblem
        from lg_ros.model import load_gear_params
        from lg_ros.paths import config_path
        from lg_ros.scm import load_scm_config
        config = load_scm_config(config_path('scm_quick.yaml'))
        problem = GearProblem(load_gear_params(config.gear_config), model=config.model,
                              tire_model=config.tire_model, gas_volume=config.gas_volume)
        F_scm, n_scm, t_scm = _scm(problem, **config.scm_kwargs())
        F_ga, n_ga, t_ga = _nsga2(problem, 4, n_scm)
        union = np.concatenate([F_scm, F_ga])
        front = union[non_dominated(union)]
        ref = front.max(axis=0) + 0.1 * np.abs(front.max(axis=0))
        _row('gear quick', 'SCM', F_scm, n_scm, t_scm, front, ref)
        _row('gear quick', 'NSGA-II', F_ga, n_ga, t_ga, front, ref)
        print('gear: IGD against the non-dominated union of both methods; HV reference '
              f'point {np.array2string(ref, precision=3)} (objectives / |baseline|)')


if __name__ == '__main__':
    main()
