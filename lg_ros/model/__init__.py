"""Landing-gear drop physics (MODEL.md §1-§8, §12): models, integrator, objectives. No ROS here."""
from lg_ros.model.compiled_cache import drop_stale_cache

drop_stale_cache()   # before a compiled function first loads from numba's cache
from lg_ros.model.design import (DESIGN_LOWER, DESIGN_NAMES, DESIGN_UNITS, DESIGN_UPPER,
                                 DESIGN_V0, PAPER_OPTIMUM, check_design, draw_designs,
                                 parse_design, validate_designs)
from lg_ros.model.drop import (GEAR_METRIC_NAMES, METRIC_NAMES, METRIC_UNITS, OBJECTIVE_NAMES,
                               OBJECTIVE_UNITS, PAPER_TIRE_MODELS, STEP, TIRE_MODE_NAMES, TIRE_MODELS, DropResult, Evaluation,
                               evaluate_conditions, evaluate_designs, evaluate_gears,
                               simulate_drop, warm_up)
from lg_ros.model.gear_file import GearFile, load_gear_file, load_gear_params
from lg_ros.model.params import PARAM_NAMES, REQUIRED_PARAM_NAMES, GearParams, gear_params_from_dict
from lg_ros.model.structure import MODELS

__all__ = [
    'DESIGN_LOWER', 'DESIGN_NAMES', 'DESIGN_UNITS', 'DESIGN_UPPER', 'DESIGN_V0', 'PAPER_OPTIMUM',
    'check_design', 'draw_designs', 'parse_design', 'validate_designs', 'GEAR_METRIC_NAMES', 'METRIC_NAMES',
    'METRIC_UNITS', 'PAPER_TIRE_MODELS',
    'OBJECTIVE_NAMES', 'OBJECTIVE_UNITS', 'STEP', 'TIRE_MODE_NAMES', 'TIRE_MODELS',
    'DropResult', 'Evaluation', 'evaluate_conditions', 'evaluate_designs', 'evaluate_gears',
    'simulate_drop', 'warm_up',
    'PARAM_NAMES',
    'REQUIRED_PARAM_NAMES', 'GearFile', 'GearParams', 'gear_params_from_dict', 'load_gear_file',
    'load_gear_params', 'MODELS',
]
