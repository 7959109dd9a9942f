"""Simple Cell Mapping multi-objective optimiser (MODEL.md §9-§10). Knows nothing about gears.

`GearProblem` (the adapter onto lg_ros.model) lives in lg_ros.gear_problem, the one module
that imports both packages; it is re-exported here lazily, so `import lg_ros.scm` does not
import the gear model.
"""
from lg_ros.scm.cells import SINK, CellGrid
from lg_ros.scm.config import ScmConfig, load_scm_config
from lg_ros.scm.descent import pareto_descent
from lg_ros.scm.metrics import averaged_hausdorff
from lg_ros.scm.optimiser import LevelCells, LevelStats, ScmProgress, ScmResult, optimise
from lg_ros.scm.pareto import knee_set, non_dominated
from lg_ros.scm.problem import EvaluationCache, Problem
from lg_ros.scm.unravel import PERIODIC, SINK_KIND, TRANSIENT, Unravelled, unravel

__all__ = [
    'SINK', 'CellGrid', 'ScmConfig', 'load_scm_config', 'pareto_descent',
    'averaged_hausdorff', 'LevelCells', 'LevelStats', 'ScmProgress', 'ScmResult', 'optimise',
    'knee_set', 'non_dominated', 'EvaluationCache', 'Problem', 'PERIODIC', 'SINK_KIND',
    'TRANSIENT', 'Unravelled', 'unravel', 'GearProblem',
]


def __getattr__(name: str):
    if name == 'GearProblem':
        from lg_ros.gear_problem import GearProblem
        return GearProblem
    raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
