"""`lg optimise`: the gear's Simple Cell Mapping optimisation, offline (no ROS).

Writes into --out: pareto.csv and knee.csv (designs, objectives, metrics), pareto.png (a
scatter matrix of F1-F4 coloured by F4, knee set marked) and summary.json (the run's
counts and the chosen knee design against the baseline).
"""
from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

from lg_ros.cli.progress import LevelProgressBar

# The paper's reported changes of its chosen knee design against the baseline (MODEL.md §11)
PAPER_CHANGES = {'peak_acceleration': '-18%', 'F1': '-6%', 'efficiency': '+10%',
                 'max_stroke': '+19%', 'F3': '-18%', 'settling_time': '+0.53 s'}
COMPARED = [('peak_acceleration', 'peak |acceleration|', 'm/s^2'),
            ('F1', 'integral of a^2', '(m/s^2)^2*s'), ('efficiency', 'efficiency', '-'),
            ('max_stroke', 'stroke', 'm'), ('F3', 'peak stress (rod 1)', 'Pa'),
            ('settling_time', 'settling time', 's')]


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        'optimise', help='optimise the gear design by Simple Cell Mapping (offline)',
        description='Multi-objective optimisation of q = [P0, A0, k2, c2] by SCM with '
                    'subdivision (MODEL.md §9-§10), without ROS.')
    parser.add_argument('--config', type=Path, default=None,
                        help='SCM run config YAML (default: the packaged config/scm.yaml)')
    parser.add_argument('--set', dest='overrides', action='append', default=[],
                        metavar='KEY=VALUE', help='override a config key (YAML value); repeatable')
    parser.add_argument('--checkpoint', type=Path, default=None,
                        help='save the run here after every batch, and resume from it if present')
    parser.add_argument('--out', type=Path, default=Path('bags/optimise'),
                        help='output directory (default: bags/optimise)')
    parser.add_argument('--no-progress', action='store_true', help='no progress bar')
    parser.set_defaults(run=run)


def _overrides(items: list[str]) -> str:
    from lg_ros.errors import ConfigError
    lines = []
    for item in items:
        key, sep, value = item.partition('=')
        if not sep or not key.strip():
            raise ConfigError(f'--set needs KEY=VALUE, got {item!r}')
        lines.append(f'{key.strip()}: {value}')
    return '\n'.join(lines)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from lg_ros.gear_problem import GearProblem
    from lg_ros.model import load_gear_params
    from lg_ros.paths import config_path
    from lg_ros.scm import knee_set, load_scm_config, optimise

    path = args.config if args.config is not None else config_path('scm.yaml')
    config = load_scm_config(path, _overrides(args.overrides) if args.overrides else None)
    params = load_gear_params(config.gear_config)
    problem = GearProblem(params, model=config.model, tire_model=config.tire_model,
                          gas_volume=config.gas_volume)
    args.out.mkdir(parents=True, exist_ok=True)
    if args.checkpoint is not None:
        args.checkpoint.parent.mkdir(parents=True, exist_ok=True)

    bar = LevelProgressBar(enabled=not args.no_progress)
    try:
        result = optimise(problem, checkpoint=None if args.checkpoint is None
                          else str(args.checkpoint), progress=_show_on(bar), **config.scm_kwargs())
    finally:
        bar.close()

    knee = knee_set(result.pareto_f, c=config.knee_c, k=config.knee_k)
    table = problem.describe(result.pareto_x)
    is_knee = np.zeros(len(result.pareto_x), bool)
    is_knee[knee] = True
    _write_csv(args.out / 'pareto.csv', problem, result, table, is_knee, np.arange(len(is_knee)))
    _write_csv(args.out / 'knee.csv', problem, result, table, is_knee, knee)
    chosen = int(knee[np.argmin(result.pareto_f[knee, 0])]) if knee.size else None
    _plot(args.out / 'pareto.png', result.pareto_f, knee, chosen)
    summary = _summary(config, result, problem, table, knee, chosen)
    (args.out / 'summary.json').write_text(json.dumps(summary, indent=2) + '\n')
    _print_summary(summary, args.out)
    return 0


def _show_on(bar: LevelProgressBar):
    """The optimiser's progress callback, drawn on the bar."""
    return lambda p: bar.show(p.level, p.n_levels, p.cells_done, p.cells_total,
                              f'evals={p.evaluations}, hits={p.cache_hits}')


def _write_csv(path: Path, problem, result, table, is_knee, rows) -> None:
    from lg_ros.model import DESIGN_NAMES, METRIC_NAMES, OBJECTIVE_NAMES
    header = (['index', 'knee', *DESIGN_NAMES, *OBJECTIVE_NAMES,
               *[f'{n}_normalised' for n in OBJECTIVE_NAMES], *METRIC_NAMES])
    with open(path, 'w', newline='') as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for i in rows:
            w.writerow([int(i), int(is_knee[i]), *[repr(float(v)) for v in result.pareto_x[i]],
                        *[repr(float(table[n][i])) for n in OBJECTIVE_NAMES],
                        *[repr(float(v)) for v in result.pareto_f[i]],
                        *[repr(float(table[n][i])) for n in METRIC_NAMES]])


def _plot(path: Path, F, knee, chosen) -> None:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    names = ['F1  ∫a² dt', 'F2  −η', 'F3  peak σ₁', 'F4  t_b']
    baseline = (1.0, -1.0, 1.0, 1.0)          # the baseline in objectives / |baseline|
    m = F.shape[1]
    fig, axes = plt.subplots(m, m, figsize=(10, 10), squeeze=False)
    fig.subplots_adjust(left=0.08, right=0.86, bottom=0.07, top=0.9, wspace=0.08, hspace=0.08)
    scatter = None
    for r in range(m):
        for c in range(m):
            ax = axes[r, c]
            if r == c:                          # the diagonal names the objective
                ax.set_xticks([])
                ax.set_yticks([])
                ax.text(0.5, 0.5, names[r], ha='center', va='center', fontsize=12,
                        transform=ax.transAxes)
                continue
            scatter = ax.scatter(F[:, c], F[:, r], c=F[:, 3], s=10, cmap='viridis')
            if len(knee):
                ax.scatter(F[knee, c], F[knee, r], s=40, facecolors='none', edgecolors='red',
                           linewidths=1.0, label='knee set')
            if chosen is not None:
                ax.scatter(F[chosen, c], F[chosen, r], s=90, marker='*', color='red',
                           label='chosen: lowest F1 in the knee set')
            ax.scatter([baseline[c]], [baseline[r]], s=60, marker='x', color='black',
                       label='baseline')
            if r == m - 1:
                ax.set_xlabel(names[c])
            elif not (r == m - 2 and c == m - 1):
                ax.set_xticklabels([])
            if c == 0:
                ax.set_ylabel(names[r])
            elif not (c == 1 and r == 0):
                ax.set_yticklabels([])
    if scatter is not None:
        fig.colorbar(scatter, cax=fig.add_axes([0.89, 0.25, 0.02, 0.5]),
                     label='F4 (t_b / baseline)')
        handles, labels = axes[0, 1].get_legend_handles_labels()
        fig.legend(handles, labels, loc='upper center', bbox_to_anchor=(0.47, 0.945), ncol=3,
                   frameon=False)
    fig.suptitle(f'Pareto front: {len(F)} points, objectives / |baseline|', y=0.975)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _summary(config, result, problem, table, knee, chosen) -> dict:
    import dataclasses

    from lg_ros.model import DESIGN_NAMES
    out = {
        'config': {k: (list(v) if isinstance(v, tuple) else v)
                   for k, v in dataclasses.asdict(config).items()},
        'wall_time_s': result.wall_time, 'evaluations': result.n_evaluations,
        'cache_hits': result.n_cache_hits, 'evaluated_this_process': result.n_evaluated_here,
        'resumed_from_checkpoint': result.n_resumed,
        'levels': [dict(level=h.level, divisions=list(h.divisions), cells_mapped=h.cells_mapped,
                        expansion_cells=h.expansion_cells, periodic=h.periodic,
                        refined=h.refined, transient=h.transient, sink=h.sink,
                        evaluations=h.evaluations, wall_time_s=h.wall_time)
                   for h in result.history],
        'pareto_points': int(len(result.pareto_x)), 'knee_points': int(len(knee)),
    }
    if chosen is not None:
        base = dict(problem.baseline_metrics)
        base.update({f'F{j + 1}': float(v) for j, v in enumerate(problem.baseline_objectives)})
        rows = []
        for key, label, unit in COMPARED:
            new, old = float(table[key][chosen]), float(base[key])
            change = (f'{new - old:+.2f} s' if key == 'settling_time'
                      else f'{100 * (new - old) / abs(old):+.1f}%')
            rows.append(dict(quantity=label, unit=unit, baseline=old, chosen=new,
                             change=change, paper=PAPER_CHANGES[key]))
        out['chosen'] = {'design': dict(zip(DESIGN_NAMES, map(float, result.pareto_x[chosen]))),
                         'baseline_design': dict(zip(DESIGN_NAMES,
                                                     map(float, problem.baseline_design))),
                         'comparison': rows}
    return out


def _print_summary(s: dict, out: Path) -> None:
    print(f'SCM: {s["pareto_points"]} Pareto points, knee set {s["knee_points"]}; '
          f'{s["evaluations"]} evaluations, {s["cache_hits"]} cache hits, '
          f'{s["wall_time_s"]:.1f} s')
    for lv in s['levels']:
        print(f'  level {lv["level"]} {"x".join(map(str, lv["divisions"]))}: '
              f'{lv["cells_mapped"]} cells ({lv["expansion_cells"]} by expansion), '
              f'{lv["periodic"]} periodic, {lv["refined"]} refined, '
              f'{lv["evaluations"]} evaluations, {lv["wall_time_s"]:.1f} s')
    if 'chosen' in s:
        d = s['chosen']['design']
        print('chosen knee design (lowest F1): ' +
              ', '.join(f'{k} = {v:.4g}' for k, v in d.items()))
        print(f'  {"quantity":22s} {"baseline":>12s} {"chosen":>12s} {"change":>9s} {"paper":>8s}')
        for r in s['chosen']['comparison']:
            print(f'  {r["quantity"]:22s} {r["baseline"]:12.5g} {r["chosen"]:12.5g} '
                  f'{r["change"]:>9s} {r["paper"]:>8s}')
    print(f'wrote {out}/pareto.csv, knee.csv, pareto.png, summary.json')
