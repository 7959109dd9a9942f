"""What a hung simulator costs `lg pipeline` at the paper's settings (config/scm.yaml).

Two runs of config/pipeline.yaml (its hang_timeout) with --simulators simulators: an
undisturbed one, and one whose simulator_0 is SIGSTOPped mid-run and left stopped, so the
watchdog must find it (its heartbeat silent for hang_timeout), kill it and restart it while
the optimiser sends its work to the others. Printed: both wall times and their ratio
(target <= 1.3), both Pareto sets compared, the supervisor's lines, with the load average
(1 min) around the runs: this machine's times move with what else runs on it.

By default the two runs go side by side, each `lg pipeline` and its nodes on a core of its
own, so that a change of load slows both alike (each run has one core: both take about
twice as long as alone); the SIGSTOP comes --stop-after s after the hung run's first
checkpoint. With --one-after-the-other they run in this process, one after the other on
the whole machine, the SIGSTOP at --at of the undisturbed run's wall time, and each node's
longest heartbeat gap is printed too. --hogs N runs them beside N CPU hogs.

    .venv/bin/python bench/bench_hang.py [--simulators 2] [--stop-after 60]
    .venv/bin/python bench/bench_hang.py --one-after-the-other [--at 0.5] [--hogs 0]
"""
from __future__ import annotations

import argparse
import os
import signal
import sys
import tempfile
import threading
import time
from contextlib import nullcontext
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO), str(REPO / 'tests')]   # lg_ros and the tests' support helpers

from loadavg import load_tag  # noqa: E402  (bench/)

TARGET = 1.3
PARETO_TOPIC = '/landing_gear/scm/pareto'


def _bag_pareto(bag: Path) -> np.ndarray:
    """The last Pareto set in a bag (sorted rows)."""
    from rosbags.highlevel import AnyReader
    from support.scm_reference import sorted_rows
    with AnyReader([bag]) as reader:
        wanted = [c for c in reader.connections if c.topic == PARETO_TOPIC]
        designs = [reader.deserialize(raw, c.msgtype).designs
                   for c, _, raw in reader.messages(connections=wanted)]
    return sorted_rows(designs[-1])


def side_by_side(args, bags: Path) -> tuple[dict, list[str]]:
    """Both runs at once, each on a core; name -> (wall time, bag, supervisor lines)."""
    from support.lg_pipeline import Pipeline
    cores = sorted(os.sched_getaffinity(0))
    flags = ('--simulators', str(args.simulators))
    runs = {name: Pipeline(bags, name, *flags, scm_yaml=args.scm, optimiser_params={},
                           cpus={core})
            for name, core in (('undisturbed', cores[0]), ('hung', cores[-1]))}
    notes = []
    try:
        hung = runs['hung']
        hung.wait_first_checkpoint()
        time.sleep(args.stop_after)
        pid = hung.nodes()['simulator_0']
        os.kill(pid, signal.SIGSTOP)
        notes.append(f'simulator_0 (pid {pid}) SIGSTOPped '
                     f'{time.monotonic() - hung.started_at:.0f} s into the run')
        codes = {name: p.wait(timeout=3600) for name, p in runs.items()}
    finally:
        for p in runs.values():
            p.close()
    if any(codes.values()):
        raise SystemExit(f'bench_hang: a run failed: {codes}\n' + '\n'.join(
            p.output()[-3000:] for p in runs.values()))
    return {name: (p.wall_time, p.bag, [line for line in p.output().splitlines()
                                        if line.startswith('lg pipeline:')])
            for name, p in runs.items()}, notes


def one_after_the_other(args, bags: Path) -> tuple[dict, list[str]]:
    """The runs in this process on the whole machine; name -> (wall time, bag, lines)."""
    from lg_ros.pipeline import PipelineOptions
    from support.cpu_hogs import cpu_hogs
    os.environ['PYTHONPATH'] = str(REPO)     # the nodes run this source tree, as lg_ros here
    runs, notes = {}, []
    with cpu_hogs(args.hogs) if args.hogs else nullcontext():
        for name in ('undisturbed', 'hung'):
            options = PipelineOptions.from_config(
                REPO / 'config' / 'pipeline.yaml', run_name=name, bags_dir=bags,
                simulators=args.simulators, scm_config=args.scm, progress=False)
            lines: list[str] = []
            stop_at = None if name == 'undisturbed' else args.at * runs['undisturbed'][0]
            run, stopped = _run(options, lines, stop_at)
            runs[name] = (run.wall_time, run.bag_dir, lines)
            gaps = ', '.join(f'{node} {gap:.2f} s'
                             for node, gap in sorted(run.heartbeat_gaps.items()))
            notes += [line for line in [stopped] if line]
            notes.append(f'{name}: longest heartbeat gaps: {gaps} {load_tag()}')
    return runs, notes


def _run(options, lines: list[str], stop_at: float | None) -> tuple[object, str]:
    """run_pipeline(options) in a thread; with `stop_at` [s], SIGSTOP simulator_0 (a child
    of this process) that long after the start. The run, and what the SIGSTOP hit."""
    from lg_ros.pipeline import run_pipeline
    from support.lg_pipeline import node_children
    outcome: dict = {}

    def target() -> None:
        try:
            outcome['run'] = run_pipeline(options, log=lines.append)
        except BaseException as exc:  # noqa: BLE001 - reported below
            outcome['error'] = exc
    thread = threading.Thread(target=target)
    started = time.monotonic()
    thread.start()
    stopped = ''
    if stop_at is not None:
        thread.join(max(0.0, started + stop_at - time.monotonic()))
        pid = node_children(os.getpid()).get('simulator_0')
        if pid is not None and thread.is_alive():
            os.kill(pid, signal.SIGSTOP)
            stopped = (f'simulator_0 (pid {pid}) SIGSTOPped {time.monotonic() - started:.0f} s '
                       'into the run')
    thread.join()
    if 'error' in outcome:
        raise SystemExit(f'bench_hang: the run failed: {outcome["error"]}\n' + '\n'.join(lines))
    return outcome['run'], stopped


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--simulators', type=int, default=2)
    parser.add_argument('--scm', type=Path, default=REPO / 'config' / 'scm.yaml')
    parser.add_argument('--stop-after', type=float, default=60.0, metavar='S',
                        help="side by side: the SIGSTOP this long after the hung run's first "
                             'checkpoint')
    parser.add_argument('--one-after-the-other', action='store_true')
    parser.add_argument('--at', type=float, default=0.5,
                        help="one after the other: the SIGSTOP at this fraction of the "
                             "undisturbed run's wall time")
    parser.add_argument('--hogs', type=int, default=0,
                        help='one after the other: CPU hogs beside both runs')
    args = parser.parse_args()
    args.scm = args.scm.resolve()
    from lg_ros.pipeline import PipelineOptions
    hang = PipelineOptions.from_config(REPO / 'config' / 'pipeline.yaml').hang_timeout
    bags = Path(tempfile.mkdtemp(prefix='bench_hang_'))
    before = load_tag()
    runs, notes = (one_after_the_other if args.one_after_the_other else side_by_side)(args, bags)
    after = load_tag()
    mode = ('one after the other' + (f', {args.hogs} CPU hogs beside' if args.hogs else '')
            if args.one_after_the_other else 'side by side, a core each')
    print(f'bench_hang: {args.scm.name}, {args.simulators} simulators, hang_timeout {hang:g} s, '
          f'{mode}  {before} -> {after}')
    for name, (wall, _, lines) in runs.items():
        print(f'  {name:<12} wall time {wall:6.1f} s')
        for line in lines:
            print(f'  {"":<12} {line}')
    for note in notes:
        print(f'  {note}')
    calm, hung = runs['undisturbed'], runs['hung']
    ratio = hung[0] / calm[0]
    same = np.array_equal(_bag_pareto(calm[1]), _bag_pareto(hung[1]))
    print(f'  hung / undisturbed wall time: {ratio:.2f} (target <= {TARGET}); Pareto sets in '
          f'the bags {"identical" if same else "DIFFER"}')
    return 0 if same and ratio <= TARGET else 1


if __name__ == '__main__':
    sys.exit(main())
