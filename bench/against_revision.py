"""This checkout's drops/s against another revision's, measured alternately in one run.

    .venv/bin/python bench/against_revision.py REV [--rounds 8] [--batches 15] [--designs 512]
                                            [--model flexible] [--tire hybrid]

REV's lg_ros and config/ are exported (`git archive`) to build/against_revision/<commit>/,
where its numba cache stays for later runs. Each round starts one process per checkout, one after
the other, each on one thread (NUMBA_NUM_THREADS=1), and takes the least CPU time of
--batches batches of the same random Table-3 designs (drawn once, by this checkout's
lg_ros.model.draw_designs, for both): this host's speed drifts by tens of per cent within
minutes, so only figures taken side by side, and their best, compare. The
ratio is this checkout's drops/s over REV's, from the least and from the median over the
rounds, with the load average.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from loadavg import load_tag  # bench/

REPO = Path(__file__).resolve().parents[1]


def export(rev: str) -> Path:
    """REV's lg_ros and config/ under build/against_revision/<commit>/ (made once)."""
    commit = subprocess.run(['git', '-C', str(REPO), 'rev-parse', '--verify', f'{rev}^{{commit}}'],
                            capture_output=True, text=True, check=True).stdout.strip()
    tree = REPO / 'build' / 'against_revision' / commit
    if not (tree / 'lg_ros').is_dir():
        tree.mkdir(parents=True, exist_ok=True)
        archive = subprocess.run(['git', '-C', str(REPO), 'archive', commit, 'lg_ros', 'config'],
                                 capture_output=True, check=True).stdout
        subprocess.run(['tar', '-x', '-C', str(tree)], input=archive, check=True)
    return tree


def draw(args: argparse.Namespace) -> Path:
    """The designs of every child's batch, in a file under build/against_revision/: an older
    revision's lg_ros need not have draw_designs."""
    sys.path.insert(0, str(REPO))    # in this process only: each child has its own lg_ros
    from lg_ros.model import draw_designs
    path = REPO / 'build' / 'against_revision' / f'designs-{args.designs}-{args.seed}.npy'
    path.parent.mkdir(parents=True, exist_ok=True)
    np.save(path, draw_designs(args.designs, args.seed))
    return path


def time_checkout(tree: Path, designs: Path, args: argparse.Namespace) -> dict:
    """The child's figures for the checkout at `tree` (its lg_ros alone on the path)."""
    env = dict(os.environ, NUMBA_NUM_THREADS='1', PYTHONPATH=str(tree))
    command = [sys.executable, str(Path(__file__).resolve()), '--child', str(tree),
               '--batches', str(args.batches), '--designs-file', str(designs),
               '--model', args.model, '--tire', args.tire]
    done = subprocess.run(command, env=env, cwd='/', capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f'against_revision: timing {tree} failed:\n{done.stderr[-3000:]}')
    return json.loads(done.stdout.splitlines()[-1])


def child(args: argparse.Namespace) -> None:
    import lg_ros
    from lg_ros.model import DESIGN_V0, evaluate_designs, load_gear_params
    tree = Path(args.child)
    assert Path(lg_ros.__file__).resolve().is_relative_to(tree.resolve()), lg_ros.__file__
    params = load_gear_params(tree / 'config' / 'gear.yaml').replace(V0=DESIGN_V0)
    designs = np.load(args.designs_file)
    compile_start = time.perf_counter()
    evaluate_designs(params, designs[:2], args.model, args.tire)
    compiled = time.perf_counter() - compile_start
    cpus = []
    for _ in range(args.batches):
        start = time.process_time()
        evaluate_designs(params, designs, args.model, args.tire)
        cpus.append(time.process_time() - start)
    print(json.dumps({'least': min(cpus), 'median': float(np.median(cpus)),
                      'compile_or_load': compiled}))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('rev', nargs='?', help='the revision to compare with (git rev)')
    parser.add_argument('--rounds', type=int, default=8)
    parser.add_argument('--batches', type=int, default=15)
    parser.add_argument('--designs', type=int, default=512)
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--model', default='flexible')
    parser.add_argument('--tire', default='hybrid')
    parser.add_argument('--child', help=argparse.SUPPRESS)
    parser.add_argument('--designs-file', help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        return child(args)
    if not args.rev:
        parser.error('the revision to compare with is required')
    checkouts = {'this checkout': REPO, args.rev: export(args.rev)}
    designs = draw(args)
    print(f'{args.designs} drops ({args.model} + {args.tire}) per batch, one thread, the least '
          f'CPU time of {args.batches} batches per process; {args.rounds} rounds')
    for name, tree in checkouts.items():   # compile (or load) each one's cache first
        print(f'  {name} ({tree}): model ready in '
              f'{time_checkout(tree, designs, args)["compile_or_load"]:.1f} s')
    least = {name: [] for name in checkouts}
    for r in range(args.rounds):
        figures = []
        for name, tree in checkouts.items():
            least[name].append(time_checkout(tree, designs, args)['least'])
            figures.append(f'{name} {least[name][-1]:.4f} s')
        print(f'  round {r + 1}: ' + ', '.join(figures) + f' {load_tag()}')
    ours, theirs = (np.array(least[name]) for name in checkouts)
    print(f'drops/s of this checkout over {args.rev}: {theirs.min() / ours.min():.3f}x from the '
          f'least ({ours.min():.4f} s against {theirs.min():.4f} s), '
          f'{np.median(theirs) / np.median(ours):.3f}x from the medians '
          f'{load_tag()}')


if __name__ == '__main__':
    main()
