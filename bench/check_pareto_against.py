"""This checkout's Pareto set of the paper's SCM run against another revision's, design by
design, with the Radau reference deciding where they differ.

    .venv/bin/python bench/check_pareto_against.py REV [--config config/scm.yaml]
                                                  [--reference 40] [--out build/pareto_against]

Both checkouts run `lg optimise --config ...` (REV exported as bench/against_revision.py
does). Every design in either Pareto set is then evaluated again by both checkouts. A
design whose F1..F3 differ by more than the accuracy guard (0.2 %) or whose t_b differs by
more than 5 ms is a difference to explain: the --reference largest of them run through the
Radau reference (tests/support/radau_reference.py), which says for each whose objectives
are right. Random designs rarely sit on a knife edge; the Pareto set collects them (late
swings that just fit the band, flights that just clear the tire's hysteresis), so a change
to the integrator that holds on random designs is checked here too. Exits 1 when this
checkout is outside the guard of the reference on a design where REV is inside it.
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
# The export and the Radau reference live beside this script and in tests/support; this
# checkout's lg_ros goes first on the parent's path only (main), since a child runs either.
sys.path[:0] = [str(REPO / 'bench'), str(REPO / 'tests')]

from against_revision import export  # noqa: E402  (bench/, one home for the export)
from loadavg import load_tag  # noqa: E402

OBJECTIVES = ('F1', 'F2', 'F3', 'F4')
GUARD_RELATIVE = 2e-3     # F1..F3, as tests/support/accuracy_cases.GUARD
GUARD_SETTLING = 0.005    # t_b, s


def _run(tree: Path, *args: str, timeout: float = 3600) -> str:
    """A child python with `tree`'s lg_ros alone first on the path; its stdout."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    done = subprocess.run([sys.executable, *args], env=env, cwd='/', capture_output=True,
                          text=True, timeout=timeout)
    if done.returncode != 0:
        sys.exit(f'check_pareto_against: {tree} failed:\n{done.stderr[-3000:]}')
    return done.stdout


def optimise(tree: Path, config: Path, out: Path) -> dict:
    """`lg optimise` of the checkout at tree into out; its summary.json."""
    code = 'import sys; from lg_ros.cli import main; sys.exit(main())'
    _run(tree, '-c', code, 'optimise', '--config', str(config), '--out', str(out),
         '--no-progress')
    return json.loads((out / 'summary.json').read_text())


def pareto_designs(out: Path) -> set[tuple[float, ...]]:
    with open(out / 'pareto.csv', newline='') as handle:
        return {tuple(float(row[k]) for k in ('P0', 'A0', 'k2', 'c2'))
                for row in csv.DictReader(handle)}


def evaluate(tree: Path, summary: dict, designs: np.ndarray, work: Path) -> np.ndarray:
    """F1..F4 of designs (NaN where a drop failed) by the checkout at tree."""
    source, target = work / 'designs.npy', work / f'objectives-{time.monotonic_ns()}.npy'
    np.save(source, designs)
    _run(tree, str(Path(__file__).resolve()), '--child', str(source), str(target),
         json.dumps(summary['config']))
    return np.load(target)


def child(source: str, target: str, config: str) -> None:
    from lg_ros.model import evaluate_designs, load_gear_params
    cfg = json.loads(config)
    gear = load_gear_params(cfg['gear_config']).replace(V0=cfg['gas_volume'])
    ev = evaluate_designs(gear, np.load(source), cfg['model'], cfg['tire_model'])
    objectives = np.where(ev.ok[:, None], ev.objectives, np.nan)
    np.save(target, objectives)


def differs(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """How far b is from a, in guards: the largest of F1..F3's relative difference over 0.2 %
    and t_b's over 5 ms (inf where one side failed and the other did not)."""
    with np.errstate(divide='ignore', invalid='ignore'):
        relative = np.abs(b[:, :3] / a[:, :3] - 1.0) / GUARD_RELATIVE
    settling = np.abs(b[:, 3] - a[:, 3]) / GUARD_SETTLING
    out = np.nanmax(np.column_stack([relative, settling]), axis=1)
    one_failed = np.isnan(a).any(axis=1) != np.isnan(b).any(axis=1)
    out[one_failed] = np.inf
    return np.nan_to_num(out, nan=0.0)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('rev', nargs='?')
    parser.add_argument('--config', type=Path, default=REPO / 'config' / 'scm.yaml')
    parser.add_argument('--reference', type=int, default=40,
                        help='the largest differences run through the Radau reference')
    parser.add_argument('--out', type=Path, default=REPO / 'build' / 'pareto_against')
    parser.add_argument('--child', nargs=3, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(*args.child)
        return 0
    if not args.rev:
        parser.error('give the revision to compare with')
    sys.path.insert(0, str(REPO))
    from support.radau_reference import reference_batch
    from lg_ros.model import load_gear_params

    theirs_tree, ours_tree = export(args.rev), REPO
    args.out.mkdir(parents=True, exist_ok=True)
    runs = {}
    for side, tree in (('this checkout', ours_tree), (args.rev, theirs_tree)):
        started = time.perf_counter()
        out = args.out / ('this' if tree is ours_tree else 'rev')
        runs[side] = (optimise(tree, args.config.resolve(), out), pareto_designs(out))
        summary = runs[side][0]
        print(f'{side:>14}: {summary["pareto_points"]} Pareto points, '
              f'{summary["evaluations"]} evaluations, {summary["cache_hits"]} cache hits '
              f'({time.perf_counter() - started:.0f} s) {load_tag()}')
    (ours_summary, ours), (_, theirs) = runs['this checkout'], runs[args.rev]
    print(f'in both sets {len(ours & theirs)}, only in this checkout\'s {len(ours - theirs)}, '
          f'only in {args.rev}\'s {len(theirs - ours)}')
    designs = np.array(sorted(ours | theirs))
    with tempfile.TemporaryDirectory(dir=args.out) as work:
        ours_obj = evaluate(ours_tree, ours_summary, designs, Path(work))
        theirs_obj = evaluate(theirs_tree, ours_summary, designs, Path(work))
    gap = differs(theirs_obj, ours_obj)
    order = np.argsort(gap)[::-1]
    beyond = int((gap > 1.0).sum())
    print(f'{len(designs)} designs evaluated by both: {beyond} differ beyond the guard '
          f'(t_b by 5 ms, F1..F3 by 0.2 %); the largest: {gap[order[0]]:.3g} guards')
    checked = list(order[:min(args.reference, beyond)])
    if not checked:
        return 0
    cfg = ours_summary['config']
    gear = load_gear_params(cfg['gear_config']).replace(V0=cfg['gas_volume'])
    refs = reference_batch([(gear, designs[i], cfg['model'], cfg['tire_model'])
                            for i in checked], processes=2)
    worse = outside = outside_rev = 0
    print(f'{"design (P0, A0, k2, c2)":<44}{"t_b ours":>10}{"theirs":>9}{"ref":>9}'
          f'{"F1 ours":>10}{"theirs":>9}{"ref":>9}  closer')
    for i, ref in zip(checked, refs):
        truth = np.where(ref.ok, ref.objectives, np.nan)[None, :]
        ours_off = differs(truth, ours_obj[i][None, :])[0]
        theirs_off = differs(truth, theirs_obj[i][None, :])[0]
        worse += ours_off > 1.0 >= theirs_off
        outside += ours_off > 1.0
        outside_rev += theirs_off > 1.0
        closer = 'ours' if ours_off < theirs_off else 'theirs' if theirs_off < ours_off else '-'
        label = ', '.join(f'{v:.4g}' for v in designs[i])
        print(f'{label:<44}{ours_obj[i, 3]:>10.4f}{theirs_obj[i, 3]:>9.4f}{truth[0, 3]:>9.4f}'
              f'{ours_obj[i, 0]:>10.3f}{theirs_obj[i, 0]:>9.3f}{truth[0, 0]:>9.3f}  {closer}')
    print(f'of {len(checked)} checked: outside the reference\'s guard, this checkout on '
          f'{outside} and {args.rev} on {outside_rev}; this checkout outside where '
          f'{args.rev} is inside on {worse}')
    return 1 if worse else 0


if __name__ == '__main__':
    sys.exit(main())
