"""Landing-gear drop physics (MODEL.md §1-§8): models, integrator, objectives. No ROS here."""
from lg_ros.model.compiled_cache import drop_stale_cache

drop_stale_cache()   # before a compiled function first loads from numba's cache
from lg_ros.model.design import (DESIGN_LOWER, DESIGN_NAMES, DESIGN_UNITS, DESIGN_UPPER,
                                 DESIGN_V0, PAPER_OPTIMUM, check_design, parse_design,
                                 validate_designs)
from lg_ros.model.drop import (METRIC_NAMES, METRIC_UNITS, OBJECTIVE_NAMES, OBJECTIVE_UNITS,
                               STEP, TIRE_MODE_NAMES, TIRE_MODELS, DropResult, Evaluation,
                               evaluate_designs, simulate_drop, warm_up)
from lg_ros.model.params import PARAM_NAMES, GearParams, gear_params_from_dict, load_gear_params
from lg_ros.model.structure import MODELS

__all__ = [
    'DESIGN_LOWER', 'DESIGN_NAMES', 'DESIGN_UNITS', 'DESIGN_UPPER', 'DESIGN_V0', 'PAPER_OPTIMUM',
    'check_design', 'parse_design', 'validate_designs', 'METRIC_NAMES', 'METRIC_UNITS',
    'OBJECTIVE_NAMES', 'OBJECTIVE_UNITS', 'STEP', 'TIRE_MODE_NAMES', 'TIRE_MODELS',
    'DropResult', 'Evaluation', 'evaluate_designs', 'simulate_drop', 'warm_up', 'PARAM_NAMES',
    'GearParams', 'gear_params_from_dict', 'load_gear_params', 'MODELS',
]
