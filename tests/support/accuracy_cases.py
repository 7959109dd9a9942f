"""evaluate_designs beside the Radau reference: the cases, tolerances and comparison shared
by tests/model/test_accuracy.py and bench/check_accuracy.py."""
from __future__ import annotations

import numpy as np

from lg_ros.model import (DESIGN_V0, MODELS, PAPER_TIRE_MODELS, GearParams, draw_designs,
                          evaluate_designs)
from support.radau_reference import reference_batch, reference_drop

# metric -> (tolerance, relative?): the acceptance of issue 2.
TOLERANCES = {'peak_tire_force': (5e-3, True), 'max_stroke': (5e-3, True),
              'efficiency': (5e-3, True), 'F3': (5e-3, True), 'F1': (1e-2, True),
              'settling_time': (0.02, False)}
# The regression guard: today's integrator sits well inside it, so a many-fold loss of
# accuracy fails even while the acceptance tolerances would still hold.
GUARD = {'peak_tire_force': 2e-3, 'max_stroke': 2e-3, 'efficiency': 2e-3, 'F3': 2e-3,
         'F1': 2e-3, 'settling_time': 0.005}
REFERENCE_RTOL = 1e-7


def random_designs(gear: GearParams, count: int, seed: int
                   ) -> list[tuple[str, GearParams, np.ndarray]]:
    """count designs drawn uniformly from the Table-3 box (V0 = 6.5e-3), seeded."""
    box = gear.replace(V0=DESIGN_V0)
    return [(f'random{seed}-{i:02d}', box, row)
            for i, row in enumerate(draw_designs(count, seed))]


def references(designs: list[tuple[str, GearParams, np.ndarray]], processes: int = 2) -> list:
    """The Radau reference of every design, model and tire law, in run_cases' order."""
    jobs = [(p, d, m, t) for _, p, d in designs for m in MODELS for t in PAPER_TIRE_MODELS]
    return reference_batch(jobs, rtol=REFERENCE_RTOL, processes=processes)


def run_cases(designs: list[tuple[str, GearParams, np.ndarray]], processes: int = 2,
              refs: list | None = None) -> list:
    """(name, model, tire, params, design, ours, ok, error, reference) for every design,
    model and tire law; ours holds the compared metrics of evaluate_designs. refs: the
    designs' references(), where they were run already."""
    refs = iter(references(designs, processes) if refs is None else refs)
    ours = {}
    for model in MODELS:
        for tire in PAPER_TIRE_MODELS:
            for params in {id(p): p for _, p, _ in designs}.values():
                rows = [i for i, (_, p, _) in enumerate(designs) if p is params]
                ev = evaluate_designs(params, np.array([designs[i][2] for i in rows]),
                                      model, tire)
                for j, i in enumerate(rows):
                    ours[i, model, tire] = (compared_values(ev, j), bool(ev.ok[j]),
                                            ev.errors[j])
    out = []
    for i, (name, params, design) in enumerate(designs):
        for model in MODELS:
            for tire in PAPER_TIRE_MODELS:
                out.append((name, model, tire, params, design, *ours[i, model, tire],
                            next(refs)))
    return out


def compared_values(ev, i) -> dict[str, float]:
    """The metrics compared with the reference, of drop i of an Evaluation."""
    return {**{k: ev.metrics[k][i] for k in ('peak_tire_force', 'max_stroke', 'efficiency',
                                             'settling_time')},
            'F1': ev.objectives[i, 0], 'F3': ev.objectives[i, 2]}


def reference_values(ref) -> dict[str, float]:
    return {**{k: ref.metrics[k] for k in ('peak_tire_force', 'max_stroke', 'efficiency',
                                           'settling_time')},
            'F1': ref.objectives[0], 'F3': ref.objectives[2]}


def settling_is_knife_edge(params, design, model, tire, tolerance) -> bool:
    """MODEL.md §6: a 1e-4 relative design change moves the reference t_b by > tolerance."""
    t_b = reference_drop(params, design, model, tire, REFERENCE_RTOL).objectives[3]
    for k in range(4):
        for sign in (1, -1):
            moved = np.array(design, dtype=float)
            moved[k] *= 1 + sign * 1e-4
            if abs(reference_drop(params, moved, model, tire, REFERENCE_RTOL).objectives[3]
                   - t_b) > tolerance:
                return True
    return False


def compare(designs, processes: int = 2, record=None, refs: list | None = None):
    """Run and compare every case. Returns (worst {metric: (error, case)}, failures,
    reference wall seconds per drop). A failure is an error beyond the acceptance
    tolerance or the regression guard (t_b only where it is not knife-edge), or a drop
    that fails on one side only. refs: as run_cases'."""
    worst: dict[str, tuple[float, str]] = {}
    failures, times = [], []
    for name, model, tire, params, design, ours, ok, error, ref in run_cases(designs,
                                                                          processes, refs):
        times.append(ref.wall_seconds)
        case = f'{name} {model} {tire}'
        if ok != ref.ok:
            failures.append(f'{case}: ours {error or "ok"}, reference {ref.error or "ok"}')
            continue
        if not ref.ok:
            if not ('bottomed' in error and ref.bottomed):
                failures.append(f'{case}: ours {error}, reference {ref.error}')
            continue
        theirs = reference_values(ref)
        for key, (tol, relative) in TOLERANCES.items():
            err = abs(ours[key] - theirs[key]) / (abs(theirs[key]) if relative else 1.0)
            if record is not None:
                record(key, err, case)
            if err >= worst.get(key, (-1.0, ''))[0]:
                worst[key] = (err, case)
            limit = min(tol, GUARD[key])
            if err > limit and not (key == 'settling_time' and settling_is_knife_edge(
                    params, design, model, tire, limit)):
                failures.append(f'{case} {key}: ours {ours[key]:.6g} reference '
                                f'{theirs[key]:.6g} (error {err:.3g} > {limit:g})')
    return worst, failures, times


# MODEL.md §12's outputs beside them, with their guard: the hub's peak acceleration and the
# strut pressures' maxima on the 1 ms output grid (relative), the honeycomb's event times
# (absolute, s; NaN on both sides where the lift never does it).
GEAR_GUARD = {'peak_hub_acceleration': (2e-3, True), 'peak_air_pressure': (2e-3, True),
              'peak_oil_pressure': (2e-3, True), 'lift_zero_time': (0.005, False),
              'lift_return_time': (0.005, False), 'lift_zero_time_2': (0.005, False)}
# In the flexible model the hub's peak acceleration is that of rod 2's kHz ringing after the
# strut leaves its stop, which the step controls through the tire deflection only: its peak
# carries the ringing's phase error and is held to the acceptance tolerance of a peak (0.5 %),
# not to the guard.
FLEXIBLE_HUB_TOLERANCE = TOLERANCES['peak_tire_force'][0]


def compare_gears(cases: list[tuple[str, GearParams, str, str]], processes: int = 2):
    """compare() for general gears (name, params, model, tire law): evaluate_gears and
    simulate_drop (for the pressures) beside the reference, on the acceptance tolerances
    and guard plus GEAR_GUARD. Returns (worst {metric: (error, case)}, failures)."""
    from lg_ros.model import evaluate_gears, simulate_drop
    refs = reference_batch([(p, None, m, t) for _, p, m, t in cases], rtol=REFERENCE_RTOL,
                           processes=processes)
    worst: dict[str, tuple[float, str]] = {}
    failures = []
    for (name, params, model, tire), ref in zip(cases, refs):
        ev = evaluate_gears([params], model, tire)
        drop = simulate_drop(params, model=model, tire_model=tire)
        case = f'{name} {model} {tire}'
        if not (ev.ok[0] and ref.ok):
            failures.append(f'{case}: ours {ev.errors[0] or "ok"}, reference {ref.error or "ok"}')
            continue
        ours = {**compared_values(ev, 0),
                'peak_hub_acceleration': ev.metrics['peak_hub_acceleration'][0],
                'peak_air_pressure': float(drop.air_pressure.max()),
                'peak_oil_pressure': float(drop.oil_pressure.max()),
                **{k: ev.metrics[k][0] for k in ('lift_zero_time', 'lift_return_time',
                                                  'lift_zero_time_2')}}
        theirs = {**reference_values(ref), **{k: ref.metrics[k] for k in GEAR_GUARD}}
        limits = {**{k: (min(tol, GUARD[k]), rel) for k, (tol, rel) in TOLERANCES.items()},
                  **GEAR_GUARD}
        if model == 'flexible':
            limits['peak_hub_acceleration'] = (FLEXIBLE_HUB_TOLERANCE, True)
        for key, (limit, relative) in limits.items():
            a, b = float(ours[key]), float(theirs[key])
            if np.isnan(a) and np.isnan(b):
                continue
            err = abs(a - b) / (abs(b) if relative else 1.0) if np.isfinite(a + b) else np.inf
            if err >= worst.get(key, (-1.0, ''))[0]:
                worst[key] = (err, case)
            if not err <= limit:
                failures.append(f'{case} {key}: ours {a:.6g} reference {b:.6g} '
                                f'(error {err:.3g} > {limit:g})')
    return worst, failures
