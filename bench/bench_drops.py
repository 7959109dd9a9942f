"""Throughput of evaluate_designs beside the scipy Radau reference, in one run.

512 random designs in the Table-3 box (V0 = 6.5e-3), full 5 s drops, for flexible + hybrid
(the paper's improved model) and two_mass + linear (the conventional one). Numba compile
(or cache load) time is excluded and reported on its own. The reference runs the first
--reference designs of the same batch in 2 worker processes; its ratio compares like with
like: CPU time per drop against the batch's CPU time per drop (all its threads), and wall
time per drop with both using the 2 cores. The batch is timed --repeat times and its
figures are the medians: one run of 512 drops takes about 0.2 s, so a moment's load moves
it by a quarter, while each reference drop takes seconds. Every figure carries the load
average (1 min) read when it was measured: other processes on this machine slow all of them.

Beside this integrator's steps on the reference designs it prints Radau's (order 5) at the
careful user's rtol and at the loosest rtol as accurate as this integrator: how many
steps a higher-order step could save.

    .venv/bin/python bench/bench_drops.py [--designs 512] [--reference 8] [--seed 0]
                                          [--repeat 5]
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

# The Radau reference is test code (tests/support/radau_reference.py), not part of lg_ros.
REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO), str(REPO / 'tests')]   # this checkout's lg_ros, not an installed one

from loadavg import load_tag  # noqa: E402  (bench/)

CASES = (('flexible', 'hybrid'), ('two_mass', 'linear'))
GENERAL = ('flexible', 'table')     # the general gear of general_gear(), MODEL.md §12


def general_gear(params):
    """The paper gear made general (MODEL.md §12) with the same designs and Tf: its own
    hydraulic area, a gauge charging pressure, a table tire of the Hertz law's points and a
    honeycomb lift of the gear's weight."""
    import numpy as np
    d = np.linspace(0.0, 0.2, 21)
    return params.replace(
        A_hyd=0.8 * params.A, p_atm=101325.0, tire_model='table',
        tire_table=[[float(x), float(params.hertz_stiffness * x ** 1.5)] for x in d],
        lift_model='honeycomb', honeycomb_force=params.total_mass * params.g,
        honeycomb_stiffness=1.0e7)


# The careful user's anchor: scipy Radau at the loosest of these rtol that keeps every one of
# the reference designs inside the guard of the rtol 1e-7 reference (tests/support).
ANCHOR_RTOLS = (1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5)

# Arithmetic of one composite step with n modes, counted from the code (a multiply-add is
# two flops): bathe.advance's three passes over the modes (23, 29 and 8 per mode),
# integrator._step_end's one pass (40 per mode), and per Newton evaluation of the two force
# laws with their 2x2 Jacobian (about 70: the gas law's power, the orifice's square, the
# tire law); a step does at least one evaluation per stage plus one per iteration. The rest
# of the step (event test, accept, objectives) is about 60.
FLOPS_PER_MODE = 23 + 29 + 8 + 40
FLOPS_PER_LAW_EVALUATION = 70
FLOPS_PER_STEP_FIXED = 60
# One core's peak: 2 scalar FMA per cycle (4 flops), or 4 doubles each with 256-bit SIMD
# across designs (16 flops) on this AMD EPYC, at the clock /proc/cpuinfo reports.
SCALAR_FLOPS_PER_CYCLE = 4
SIMD_FLOPS_PER_CYCLE = 16


def _clock_ghz() -> float:
    try:
        with open('/proc/cpuinfo', encoding='ascii') as handle:
            mhz = [float(line.split(':')[1]) for line in handle if line.startswith('cpu MHz')]
        return max(mhz) / 1000.0
    except (OSError, ValueError, IndexError):
        return float('nan')


def step_flops(n_modes: int, newton_per_step: float) -> float:
    """The floating-point operations of one composite step (see FLOPS_PER_MODE)."""
    evaluations = 2.0 + newton_per_step
    return (FLOPS_PER_MODE * n_modes + FLOPS_PER_LAW_EVALUATION * evaluations
            + FLOPS_PER_STEP_FIXED)


def _within_guard(loose, tight) -> bool:
    from support.accuracy_cases import GUARD, reference_values
    if loose.ok != tight.ok:
        return False
    if not tight.ok:
        return True
    ours, theirs = reference_values(loose), reference_values(tight)
    for key, limit in GUARD.items():
        scale = 1.0 if key == 'settling_time' else abs(theirs[key])
        if not abs(ours[key] - theirs[key]) <= limit * scale:
            return False
    return True


def careful_user_anchor(jobs, tight) -> tuple[float, list]:
    """(rtol, the drops' reference results) of scipy Radau at the loosest ANCHOR_RTOLS that
    holds the guard on every job against the tight reference results; (nan, tight) if none
    does."""
    from support.radau_reference import reference_batch
    for rtol in ANCHOR_RTOLS:
        loose = reference_batch(jobs, rtol=rtol, processes=2)
        if all(_within_guard(a, b) for a, b in zip(loose, tight)):
            return rtol, loose
    return float('nan'), tight


def _batch_wall(params, designs, model, tire) -> float:
    """Wall time of one batch through evaluate_designs."""
    from lg_ros.model import evaluate_designs
    wall0 = time.perf_counter()
    evaluate_designs(params, designs, model, tire)
    return time.perf_counter() - wall0


def _run(params, designs, model, tire, repeat):
    """The batch through evaluate_designs, timed `repeat` times (the median wall and CPU
    times, and the walls), then its integrator counters."""
    from lg_ros.model import evaluate_designs
    from lg_ros.model import drop as drop_api
    from lg_ros.model import integrator as core
    walls, cpus = [], []
    for _ in range(repeat):
        cpu0, wall0 = time.process_time(), time.perf_counter()
        ev = evaluate_designs(params, designs, model, tire)
        walls.append(time.perf_counter() - wall0)
        cpus.append(time.process_time() - cpu0)
    wall, cpu = float(np.median(walls)), float(np.median(cpus))
    load = load_tag()
    metrics = np.empty((len(designs), core.N_METRICS))
    status = np.empty(len(designs), dtype=np.int64)
    drop_api._run_batch(params, model, designs, tire, metrics, status)
    return ev, wall, cpu, load, metrics, np.array(walls)


def _worst_error(ev, refs) -> tuple[float, str]:
    """The largest relative error of the batch's first drops against the references, and
    what it is in."""
    from support.accuracy_cases import compared_values
    return _worst_relative([compared_values(ev, i) if ev.ok[i] else None
                            for i in range(len(refs))], refs)


def _worst_relative(values, refs) -> tuple[float, str]:
    """The largest relative error of values (a dict per drop, None where it failed) against
    the references' (support.accuracy_cases.reference_values), and what it is in."""
    from support.accuracy_cases import TOLERANCES, reference_values
    worst = (0.0, '')
    for ours, ref in zip(values, refs):
        if ours is None or not ref.ok:
            continue
        theirs = reference_values(ref)
        for key, (_, relative) in TOLERANCES.items():
            if relative:
                worst = max(worst, (abs(ours[key] / theirs[key] - 1), key))
    return worst


def as_accurate_radau(jobs, tight, error: float, rtol: float,
                      results: list) -> tuple[float, list, float]:
    """(rtol, results, worst error) of scipy Radau at the loosest ANCHOR_RTOLS, from the
    given rtol and its results on, whose worst relative error against the tight references
    is at most `error`; the tightest if none is."""
    from support.accuracy_cases import reference_values
    from support.radau_reference import reference_batch

    def worst(found):
        return _worst_relative([reference_values(r) if r.ok else None for r in found],
                               tight)[0]
    found = worst(results)
    for tighter in (r for r in ANCHOR_RTOLS if r < rtol):
        if found <= error:
            break
        rtol, results = tighter, reference_batch(jobs, rtol=tighter, processes=2)
        found = worst(results)
    return rtol, results, found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--designs', type=int, default=512)
    parser.add_argument('--reference', type=int, default=8,
                        help='designs also run through the Radau reference (the anchor: 8)')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--repeat', type=int, default=5,
                        help='timed runs of the batch; the figures take their median')
    args = parser.parse_args()
    if not 1 <= args.reference <= args.designs:
        parser.error(f'--reference must be between 1 and --designs ({args.designs}): the '
                     f'anchor and the accuracy lines need reference drops')

    import numba
    from lg_ros.model import DESIGN_V0, draw_designs, evaluate_designs, load_gear_params
    from lg_ros.model import drop as drop_api
    from lg_ros.model import integrator as core
    from lg_ros.model.structure import build_structure
    from support.radau_reference import reference_batch
    params = load_gear_params().replace(V0=DESIGN_V0)
    designs = draw_designs(args.designs, args.seed)
    t1 = time.perf_counter()
    for model, tire in CASES:
        evaluate_designs(params, designs[:2], model, tire)   # compile or load the cache
    general = general_gear(params)
    evaluate_designs(general, designs[:2], *GENERAL)
    compile_s = time.perf_counter() - t1
    ladder = drop_api.step_ladder()
    print(f'{args.designs} random Table-3 designs (seed {args.seed}), Tf = {params.Tf:g} s; '
          f'step ladder {ladder[0] * 1e6:g} us .. {ladder[-1] * 1e3:g} ms, tolerances '
          f'{drop_api.TOL_DISPLACEMENT:g} m, {drop_api.TOL_VELOCITY:g} m/s')
    print(f'machine: {os.cpu_count()} cpus, numba threads {numba.get_num_threads()} '
          f'({numba.threading_layer()} layer); numba compile / cache load {compile_s:.1f} s '
          f'{load_tag()}')
    for model, tire in CASES:
        ev, wall, cpu, load, m, walls = _run(params, designs, model, tire,
                                             max(1, args.repeat))
        ok = ev.ok
        steps = m[:, core.M_STEPS]
        trials = m[:, core.M_TRIALS]
        newton = m[:, core.M_NEWTON_TOTAL].sum() / trials.sum()
        count = args.designs
        refs = reference_batch([(params, d, model, tire) for d in designs[:args.reference]],
                               processes=2)
        ref_load = load_tag()
        ref_cpu = np.array([r.cpu_seconds for r in refs])
        ref_walls = np.array([r.wall_seconds for r in refs])
        ref_wall = ref_walls.sum() / 2 / len(refs)        # 2 processes ran side by side
        err, key = _worst_error(ev, refs)
        jobs = [(params, d, model, tire) for d in designs[:args.reference]]
        anchor_rtol, anchor = careful_user_anchor(jobs, refs)
        anchor_cpu = np.array([r.cpu_seconds for r in anchor])
        anchor_load = load_tag()
        print(f'\n{model} + {tire}: {int((~ok).sum())} of {count} drops failed (bottomed etc.)')
        print(f'  drops/s                     {count / wall:10.0f}          {load}  (median of '
              f'{len(walls)} runs; {count / walls.max():.0f}-{count / walls.min():.0f})')
        print(f'  CPU time per drop           {cpu / count * 1e3:10.3f} ms       {load}')
        n_modes = build_structure(params, model).n
        flops = step_flops(n_modes, newton)
        ghz = _clock_ghz()
        print(f'  ns per design-step (CPU)    {cpu / trials.sum() * 1e9:10.0f}          {load}')
        print(f'  arithmetic floor            {flops / (SCALAR_FLOPS_PER_CYCLE * ghz):10.0f} ns'
              f' scalar, {flops / (SIMD_FLOPS_PER_CYCLE * ghz):.0f} ns SIMD ({flops:.0f} flops'
              f' per step, {n_modes} modes, {ghz:.2f} GHz)')
        print(f'  steps per drop              {steps.mean():10.0f} mean, {steps.max():.0f} max'
              f' (plus {(trials - steps).mean():.0f} rejected or locating trials)')
        print(f'  Newton iterations per step  {newton:10.2f}  (both stages together)')
        refined = m[:, core.M_REFINED]
        print(f'  integrated again for t_b    {(refined > 0).mean() * 100:10.1f} % of the drops '
              f'({(refined > 1).mean() * 100:.1f} % twice; included above)')
        print(f'  Radau reference, {len(refs)} drops  {ref_cpu.mean():10.2f} s CPU per drop '
              f'(spread {ref_cpu.min():.2f}-{ref_cpu.max():.2f} s) {ref_load}')
        print(f'  ratio, CPU per drop         {ref_cpu.mean() / (cpu / count):10.0f}x         '
              f'{ref_load}')
        print(f'  ratio, wall per drop        {ref_wall / (wall / count):10.0f}x          '
              f'(both on 2 cores) {ref_load}')
        print(f'  careful user: Radau rtol {anchor_rtol:<8.0e}{anchor_cpu.mean():6.2f} s CPU per '
              f'drop, the loosest of {", ".join(f"{r:.0e}" for r in ANCHOR_RTOLS)} in the guard '
              f'on these {len(refs)} drops {anchor_load}')
        print(f'  ratio to the careful user   {anchor_cpu.mean() / (cpu / count):10.0f}x '
              f'        (CPU per drop)')
        # Radau IIA is of order 5: its steps beside ours on the same drops, at the guard and
        # at our own accuracy, say how many steps a higher-order step could save.
        ours_steps = steps[:len(refs)].mean()
        print(f'  steps, careful user          {np.mean([r.steps for r in anchor]):9.0f} per drop'
              f' (Radau IIA: order 5, 3 stages a step); this integrator {ours_steps:.0f} on the'
              f' same {len(refs)} drops')
        if np.isfinite(anchor_rtol):
            rtol, same, same_err = as_accurate_radau(jobs, refs, err, anchor_rtol, anchor)
            print(f'  steps, Radau as accurate     {np.mean([r.steps for r in same]):9.0f} per drop'
                  f' at rtol {rtol:.0e} (worst error {same_err * 100:.3f} %, this integrator\'s'
                  f' {err * 100:.3f} %)')
        print(f'  worst error vs reference    {err * 100:10.3f} %  ({key}, on its '
              f'{len(refs)} designs)')
    # The general gear against the paper gear's first case batch for batch, alternately:
    # this machine's speed drifts over a run by more than the ratio's margin.
    ev, _, _, _, m, _ = _run(general, designs, *GENERAL, 1)
    general_walls, paper_walls = [], []
    for _ in range(max(1, args.repeat)):
        general_walls.append(_batch_wall(general, designs, *GENERAL))
        paper_walls.append(_batch_wall(params, designs, *CASES[0]))
    load = load_tag()
    wall = float(np.median(general_walls))
    print(f'\ngeneral gear (A_hyd, p_atm, table tire, honeycomb lift; {GENERAL[0]}): '
          f'{int((~ev.ok).sum())} of {args.designs} drops failed')
    print(f'  drops/s                     {args.designs / wall:10.0f}          {load}  '
          f'({float(np.median(paper_walls)) / wall:.2f}x the paper gear\'s {GENERAL[0]} + '
          f'{CASES[0][1]}, timed alternately with it, median of {len(general_walls)})')
    print(f'  steps per drop              {m[:, core.M_STEPS].mean():10.0f} mean')


if __name__ == '__main__':
    main()
