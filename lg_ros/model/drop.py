"""Public drop API: `simulate_drop` (one drop, time series) and `evaluate_designs` (a batch).

Both call the same compiled integrator (lg_ros.model.integrator.drop_one), so a design's
objectives are bit-identical whichever way it is simulated.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Sequence

import numba
import numpy as np

from lg_ros.errors import DesignError
from lg_ros.model import integrator as core
from lg_ros.model import sampling
from lg_ros.model.design import check_design, validate_designs
from lg_ros.model.gear_keys import PAPER_TIRE_LAWS, TIRE_LAWS
from lg_ros.model.params import GearParams
from lg_ros.model.packing import compiled_gear, design_rows, pack_parameters, structure_key
from lg_ros.model.structure import MODELS, initial_displacement, rod_stresses

TIRE_MODELS: tuple[str, ...] = TIRE_LAWS
PAPER_TIRE_MODELS: tuple[str, ...] = PAPER_TIRE_LAWS   # the paper's three (no table)
TIRE_MODE_NAMES: tuple[str, ...] = ('none', 'linear', 'hertz', 'table')  # tire_mode: 0 = no contact
OBJECTIVE_NAMES: tuple[str, str, str, str] = ('F1', 'F2', 'F3', 'F4')
OBJECTIVE_UNITS: tuple[str, str, str, str] = ('(m/s^2)^2*s', '-', 'Pa', 's')
METRIC_NAMES: tuple[str, ...] = ('efficiency', 'peak_tire_force', 'peak_strut_force', 'max_stroke',
                                 'peak_acceleration', 'settling_time', 'final_displacement')
# MODEL.md §12's outputs beside them: the hub's peak |acceleration| and when the honeycomb
# lift first falls to zero, first comes back and falls to zero again (NaN where it does
# not). They are in every DropResult and Evaluation, not in the messages' fixed fields.
GEAR_METRIC_NAMES: tuple[str, ...] = ('peak_hub_acceleration', 'lift_zero_time',
                                      'lift_return_time', 'lift_zero_time_2')
METRIC_UNITS: dict[str, str] = {'efficiency': '-', 'peak_tire_force': 'N',
                                'peak_strut_force': 'N', 'max_stroke': 'm',
                                'peak_acceleration': 'm/s^2', 'settling_time': 's',
                                'final_displacement': 'm', 'peak_hub_acceleration': 'm/s^2',
                                'lift_zero_time': 's', 'lift_return_time': 's',
                                'lift_zero_time_2': 's'}

# The output grid: the fuselage displacement for t_b and simulate_drop's time series are
# sampled every STEP (interpolated between the integrator's own steps).
STEP = 1e-3
# The integrator's step ladder: MIN_STEP * sqrt(2)^k for k < STEP_RUNGS (6.25 us ... 25.6
# ms), and the local error tolerances that choose the rung. Measured against the Radau
# reference (README "Simulating a drop"): t_b needs the tight displacement tolerance (at
# 1e-6 m it was 0.077 s off on some designs, against 0.003 s here); at 1e-2 m/s on the rates,
# F3 of the flexible Table-3 corner +--+ was 1.1 % off. The bottom rung is below the
# microseconds in which the oil damper brakes the rod-end nodes when the strut leaves its
# extension stop: with a 25 us floor those steps passed their tolerance up to 1e4-fold and
# the strut-force peak at the release, hence the efficiency, was 0.17 % off.
MIN_STEP = 6.25e-6
LADDER_RATIO = 2.0 ** 0.5
STEP_RUNGS = 25
TOL_DISPLACEMENT = 1e-7    # m, on the stroke, tire deflection and fuselage displacement
TOL_VELOCITY = 4e-4        # m/s, on their rates

# drop_batch's rows are handed to the threads this many at a time, as each thread comes
# free (TBB's work stealing; numba's other threading layers ignore it and give each thread
# one fixed block). A drop costs 0.1-5 ms, far above the cost of a task. Neighbouring
# designs (an SCM batch comes in cell order) take alike long, and a thread slowed by long
# drops or by another process on its core then takes fewer of them instead of holding the
# whole batch up.
DROPS_PER_TASK = 1

_TIRE_CODES = {'linear': core.TIRE_LINEAR, 'hertz': core.TIRE_HERTZ, 'hybrid': core.TIRE_HYBRID,
               'table': core.TIRE_TABLE}
_METRIC_INDEX = {'efficiency': core.M_EFFICIENCY, 'peak_tire_force': core.M_PEAK_TIRE,
                 'peak_strut_force': core.M_PEAK_STRUT, 'max_stroke': core.M_MAX_STROKE,
                 'peak_acceleration': core.M_PEAK_ACC, 'settling_time': core.M_SETTLING,
                 'final_displacement': core.M_FINAL_U0,
                 'peak_hub_acceleration': core.M_PEAK_HUB_ACC,
                 'lift_zero_time': core.M_LIFT_ZERO, 'lift_return_time': core.M_LIFT_RETURN,
                 'lift_zero_time_2': core.M_LIFT_ZERO_2}
_STATUS_TEXT = {core.BOTTOMED: 'bottomed', core.NONFINITE: 'non-finite state',
                core.NEWTON_FAILED: 'force iteration did not converge',
                core.DIVERGED: f'diverged (fuselage beyond {core.DIVERGED_DISPLACEMENT:g} m '
                               f'or forces beyond 1e300 N)'}


def _check_model(model: str, tire_model: str | None, params: GearParams) -> str:
    """The tire law of a drop: the one asked for, or the gear's own (tire_model)."""
    if model not in MODELS:
        raise ValueError(f'model must be one of {", ".join(MODELS)}, got {model!r}')
    tire = params.tire_model if tire_model is None else tire_model
    if tire not in TIRE_MODELS:
        raise ValueError(f'tire_model must be one of {", ".join(TIRE_MODELS)}, got {tire_model!r}')
    if tire == 'table' and params.tire_table is None:
        raise ValueError('tire_model table needs the gear\'s tire_table [[d, F], ...]')
    return tire


def step_ladder() -> np.ndarray:
    """The integrator's step sizes, MIN_STEP * LADDER_RATIO^k, k < STEP_RUNGS."""
    return MIN_STEP * LADDER_RATIO ** np.arange(STEP_RUNGS)


def _objectives(metrics: np.ndarray) -> np.ndarray:
    """F1..F4 from a drop's metrics (..., N_METRICS): the last axis holds the metrics."""
    return np.stack([metrics[..., core.M_F1], -metrics[..., core.M_EFFICIENCY],
                     metrics[..., core.M_F3], metrics[..., core.M_SETTLING]], axis=-1)


def _error_text(status: int, metrics: np.ndarray) -> str:
    if status == core.OK:
        return ''
    text = _STATUS_TEXT.get(int(status), f'failed (status {status})')
    if status == core.BOTTOMED:
        return f'bottomed: stroke {metrics[core.M_MAX_STROKE]:.4g} m exceeded s_max'
    if math.isfinite(metrics[core.M_FAIL_TIME]):
        text += f' at t = {metrics[core.M_FAIL_TIME]:.4g} s'
    return text


@dataclass
class DropResult:
    """One drop (MODEL.md §5-§6). Time series are sampled every dt_out; tire_mode indexes
    TIRE_MODE_NAMES (0 = not in contact). For the two-mass model the nodal arrays hold the
    rigid bodies (rod-1 nodes = y1, rod-2 nodes = y2) and the stresses are those of rigid rods
    (see lg_ros.model.structure.rod_stresses)."""
    t: np.ndarray
    fuselage_displacement: np.ndarray
    fuselage_velocity: np.ndarray
    fuselage_acceleration: np.ndarray
    stroke: np.ndarray
    stroke_rate: np.ndarray
    strut_force: np.ndarray
    air_force: np.ndarray
    oil_force: np.ndarray
    friction_force: np.ndarray
    tire_deflection: np.ndarray
    tire_deflection_rate: np.ndarray
    tire_force: np.ndarray
    tire_mode: np.ndarray
    tire_law: np.ndarray
    nodal_displacement: np.ndarray
    nodal_velocity: np.ndarray
    nodal_stress: np.ndarray
    avg_stress_rod1: np.ndarray
    avg_stress_rod2: np.ndarray
    air_pressure: np.ndarray        # MODEL.md §12: p_air and p_oil (gauge when p_atm > 0)
    oil_pressure: np.ndarray
    hub_acceleration: np.ndarray    # u7'' (y2'' in the two-mass model)
    lift: np.ndarray                # L on the upper mass, N
    objectives: np.ndarray
    metrics: dict[str, float]
    ok: bool
    bottomed: bool
    error: str
    design: np.ndarray
    model: str
    tire_model: str
    law_switches: int = 0
    tire_mode_names: tuple[str, ...] = field(default=TIRE_MODE_NAMES)

    @property
    def stop_force(self) -> np.ndarray:
        """Extension/bottoming stop part of the strut force, N."""
        return self.strut_force - self.air_force - self.oil_force - self.friction_force


@dataclass
class Evaluation:
    """A batch of drops: objectives (B, 4), NaN where not ok; metrics name -> (B,)."""
    objectives: np.ndarray
    ok: np.ndarray
    errors: list[str]
    metrics: dict[str, np.ndarray]
    bottomed: np.ndarray
    designs: np.ndarray
    model: str
    tire_model: str


def simulate_drop(params: GearParams, design: Sequence[float] | None = None,
                  model: str = 'flexible', tire_model: str | None = None,
                  dt_out: float = 1e-3, *, step: float | None = None) -> DropResult:
    """Simulate one drop from touchdown to Tf and return its time series and objectives.

    design = [P0, A0, k2, c2] (None: the values in params). dt_out must be a multiple of the
    output grid STEP (samples are interpolated between the integrator's steps). A bottomed
    or diverged drop returns ok=False, NaN objectives and the error; its time series are
    kept up to the failure (a bottomed drop runs on its stop).
    `step` overrides the integrator's steps with one uniform step (and samples on its grid),
    for convergence studies; objectives then differ from evaluate_designs' by the
    discretisation error.
    """
    tire = _check_model(model, tire_model, params)
    design_arr = np.array(params.design if design is None else check_design(design))
    coarse = STEP if step is None else step
    ratio = dt_out / coarse
    every = int(round(ratio))
    if every < 1 or abs(ratio - every) > 1e-9 * ratio:
        raise ValueError(f'dt_out must be a positive multiple of the output grid step '
                         f'{coarse:g} s, got {dt_out!r}')
    p = params if design is None else params.with_design(design_arr)
    prob = compiled_gear(p, model, step_ladder() if step is None else np.array([float(step)]))
    n = prob.structure.n
    rows = int(round(p.Tf / coarse)) // every + 1
    rec = np.full((rows, sampling.N_REC_FIXED + 3 * n), np.nan)
    metrics = np.empty(core.N_METRICS)
    status = core.drop_one(prob.gear, initial_displacement(p, model), pack_parameters(p),
                           _TIRE_CODES[tire], p.Tf, coarse, TOL_DISPLACEMENT, TOL_VELOCITY,
                           False, every, rec, metrics)
    ok = status == core.OK
    u = rec[:, sampling.N_REC_FIXED:sampling.N_REC_FIXED + n]
    v = rec[:, sampling.N_REC_FIXED + n:sampling.N_REC_FIXED + 2 * n]
    a = rec[:, sampling.N_REC_FIXED + 2 * n:]
    nodal_u = u if n == 8 else u[:, [0, 0, 0, 0, 1, 1, 1, 1]]
    nodal_v = v if n == 8 else v[:, [0, 0, 0, 0, 1, 1, 1, 1]]
    nodal_stress, avg1, avg2 = rod_stresses(p, model, u, a, rec[:, sampling.R_FS])
    objectives = _objectives(metrics) if ok else np.full(4, np.nan)
    metric_values = {name: float(metrics[i]) if ok else math.nan
                     for name, i in _METRIC_INDEX.items()}
    return DropResult(
        t=np.arange(rows) * dt_out,
        fuselage_displacement=u[:, 0], fuselage_velocity=v[:, 0], fuselage_acceleration=a[:, 0],
        stroke=rec[:, sampling.R_S], stroke_rate=rec[:, sampling.R_SD],
        strut_force=rec[:, sampling.R_FS],
        air_force=rec[:, sampling.R_FA], oil_force=rec[:, sampling.R_FL],
        friction_force=rec[:, sampling.R_FF], tire_deflection=rec[:, sampling.R_D],
        tire_deflection_rate=rec[:, sampling.R_DD], tire_force=rec[:, sampling.R_FT],
        tire_mode=np.nan_to_num(rec[:, sampling.R_MODE]).astype(np.int8),
        tire_law=np.nan_to_num(rec[:, sampling.R_LAW]).astype(np.int8),
        nodal_displacement=nodal_u, nodal_velocity=nodal_v, nodal_stress=nodal_stress,
        avg_stress_rod1=avg1, avg_stress_rod2=avg2,
        air_pressure=rec[:, sampling.R_FA] / p.A,
        oil_pressure=rec[:, sampling.R_FA] / p.A + rec[:, sampling.R_FL] / p.hydraulic_area,
        hub_acceleration=a[:, -1], lift=_lift(p, model, rec[:, sampling.R_LIFT]),
        objectives=objectives,
        metrics=metric_values, ok=bool(ok), bottomed=status == core.BOTTOMED,
        error=_error_text(status, metrics), design=design_arr, model=model, tire_model=tire,
        law_switches=int(metrics[core.M_LAW_SWITCHES]))


def _lift(p: GearParams, model: str, recorded: np.ndarray) -> np.ndarray:
    """The lift series of a drop: the honeycomb's as integrated, or the constant lift."""
    if p.lift_model == 'honeycomb':
        return recorded
    constant = p.lift if model == 'flexible' else p.two_mass_lift
    return np.where(np.isnan(recorded), np.nan, constant)


def _pin_errors(params: GearParams, designs: Any, errors: list[str]) -> list[str]:
    """errors with the designs whose A0 a metering pin closes (A0 - Apin(s) <= 0 on
    [0, s_max]) named: the gear alone cannot check A0, which the design sets."""
    closing = params.pin_area_max
    if closing == 0.0:
        return errors
    out = list(errors)
    for i, (row, error) in enumerate(zip(designs, errors)):
        if not error and float(np.asarray(row, dtype=float)[1]) <= closing:
            out[i] = (f'A0 = {float(np.asarray(row, dtype=float)[1]):g} m^2 must exceed the '
                      f'metering pin\'s largest area {closing:g} m^2')
    return out


def evaluate_designs(params: GearParams, designs: Any, model: str = 'flexible',
                     tire_model: str | None = None) -> Evaluation:
    """Full drops of a batch of designs (B, 4) in parallel; objectives and metrics only.

    A design that is malformed, bottoms out, diverges or goes non-finite gets ok=False,
    NaN objectives and metrics and a reason in errors; the rest of the batch is unaffected.
    """
    tire = _check_model(model, tire_model, params)
    try:
        iter(designs)
    except TypeError:   # not a batch at all: no design to attach a per-design error to
        raise DesignError(f'designs must be a (B, 4) array, got {type(designs).__name__}') from None
    input_errors = _pin_errors(params, designs, validate_designs(designs, bounded=False))
    count = len(input_errors)
    valid = np.array([not err for err in input_errors], dtype=bool)
    batch = np.full((count, 4), np.nan)
    if count == 1 and valid[0] and np.ndim(designs) == 1:
        batch[0] = np.asarray(designs, dtype=float)     # one design given as a flat row
    elif isinstance(designs, np.ndarray) and designs.ndim == 2 and designs.dtype.kind in 'fiu':
        batch[valid] = designs[valid]
    else:
        for i, (row, err) in enumerate(zip(designs, input_errors)):
            if not err:
                batch[i] = np.asarray(row, dtype=float)
    metrics = np.full((count, core.N_METRICS), np.nan)
    status = np.full(count, -1, dtype=np.int64)
    if valid.any():
        idx = np.flatnonzero(valid)
        sub_metrics = np.empty((idx.size, core.N_METRICS))
        sub_status = np.empty(idx.size, dtype=np.int64)
        _run_batch(params, model, batch[idx], tire, sub_metrics, sub_status)
        metrics[idx] = sub_metrics
        status[idx] = sub_status
    return _evaluation(metrics, status, input_errors, batch, model, tire)


def evaluate_conditions(gears: Sequence[GearParams], designs: Any, model: str = 'flexible',
                        tire_model: str | None = None) -> list[Evaluation]:
    """The batch of designs dropped under each gear's landing condition (designs x gears
    drops): one Evaluation per gear, each the one evaluate_designs(gear, designs) gives."""
    return [evaluate_designs(gear, designs, model, tire_model) for gear in gears]


def _evaluation(metrics: np.ndarray, status: np.ndarray, input_errors: list[str],
                designs: np.ndarray, model: str, tire: str) -> Evaluation:
    """An Evaluation of drops' metrics and status; rows with an input error did not run."""
    ok = status == core.OK
    errors = [''] * len(status)
    for i in np.flatnonzero(~ok):
        errors[i] = input_errors[i] or _error_text(int(status[i]), metrics[i])
    objectives = np.full((len(status), 4), np.nan)
    objectives[ok] = _objectives(metrics[ok])
    metric_arrays = {name: np.where(ok, metrics[:, j], np.nan)
                     for name, j in _METRIC_INDEX.items()}
    return Evaluation(objectives=objectives, ok=ok, errors=errors, metrics=metric_arrays,
                      bottomed=status == core.BOTTOMED, designs=designs, model=model,
                      tire_model=tire)


def evaluate_gears(gears: Sequence[GearParams], model: str = 'flexible',
                   tire_model: str | None = None) -> Evaluation:
    """One full drop of each gear, each with its own design, landing condition and law
    parameters; objectives and metrics as evaluate_designs' (and bit-identical to
    simulate_drop's). Gears that share a structure, law tables and tire law run as one
    parallel batch; the rest in a batch each. Evaluation.tire_model is the tire law of the
    drops, or 'mixed' when the gears' own laws differ.
    """
    tires = [_check_model(model, tire_model, gear) for gear in gears]
    count = len(tires)
    metrics = np.full((count, core.N_METRICS), np.nan)
    status = np.full(count, -1, dtype=np.int64)
    groups: dict[tuple, list[int]] = {}
    for i, (gear, tire) in enumerate(zip(gears, tires)):
        groups.setdefault((tire, *structure_key(gear)), []).append(i)
    for (tire, *_), rows in groups.items():
        idx = np.array(rows)
        compiled = compiled_gear(gears[rows[0]], model, step_ladder())
        params = np.array([pack_parameters(gears[i]) for i in rows])
        u_inits = np.array([initial_displacement(gears[i], model) for i in rows])
        sub_metrics = np.empty((len(rows), core.N_METRICS))
        sub_status = np.empty(len(rows), dtype=np.int64)
        with numba.parallel_chunksize(DROPS_PER_TASK):
            core.drop_batch(compiled.gear, u_inits, params, _TIRE_CODES[tire],
                            gears[rows[0]].Tf, STEP, TOL_DISPLACEMENT, TOL_VELOCITY, True,
                            sub_metrics, sub_status)
        metrics[idx] = sub_metrics
        status[idx] = sub_status
    designs = np.array([gear.design for gear in gears], dtype=float).reshape(count, 4)
    tire = tires[0] if len(set(tires)) == 1 else 'mixed'
    return _evaluation(metrics, status, [''] * count, designs, model, tire)


def _run_batch(p: GearParams, model: str, designs: np.ndarray, tire: str,
               metrics: np.ndarray, status: np.ndarray) -> None:
    """drop_batch on designs (B, 4): one structure, per-design parameters and u(0) (s0)."""
    prob = compiled_gear(p, model, step_ladder())
    rows = design_rows(p, designs)
    n = prob.structure.n
    u_inits = np.zeros((designs.shape[0], n))
    u_inits[:, :4 if n == 8 else 1] = (-designs[:, 0] * p.A / p.k_stop)[:, None]
    with numba.parallel_chunksize(DROPS_PER_TASK):
        core.drop_batch(prob.gear, u_inits, rows, _TIRE_CODES[tire], p.Tf, STEP,
                        TOL_DISPLACEMENT, TOL_VELOCITY, True, metrics, status)


def warm_up(params: GearParams | None = None, model: str = 'flexible',
            tire_model: str | None = None) -> float:
    """Compile, or load from numba's cache, both compiled paths (simulate_drop's and
    evaluate_designs') for `params` and return the seconds it took. Without params, for the
    packaged paper gear and for it under MODEL.md §12's laws, whose one compiled path
    serves every general gear: `make install` runs that, so that neither a run's first drop
    nor a real gear's first drop pays for compiling (about a minute of CPU each)."""
    from lg_ros.model.gear_file import load_gear_params
    paper = load_gear_params() if params is None else params
    gears = [paper] if params is not None else [paper, paper.replace(p_atm=101325.0)]
    started = time.perf_counter()
    for gear in gears:
        simulate_drop(gear, model=model, tire_model=tire_model)
        evaluate_designs(gear, np.array([gear.design]), model, tire_model)
    return time.perf_counter() - started
