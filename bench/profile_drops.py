"""Where a drop's CPU time goes: bench_drops.py's batch on one thread under `perf record`,
its samples attributed to the compiled functions of lg_ros.model.

numba's machine code lives in anonymous memory, so perf cannot name it by itself. The
batch runs in a child process that compiles the model afresh (a private NUMBA_CACHE_DIR,
so that every compiled function still has its LLVM module to name it), writes perf's JIT
map /tmp/perf-<pid>.map with each function's address, and then runs the batch --rounds
times while perf samples it. Functions that numba or LLVM inlined count in their caller's
share. Needs perf (Debian: linux-perf); the compile takes about a minute.

    .venv/bin/python bench/profile_drops.py [--designs 512] [--rounds 15] [--model flexible]
                                            [--tire hybrid] [--top 20]
"""
from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO), str(REPO / 'bench')]   # this checkout's lg_ros; bench/

from loadavg import load_tag  # noqa: E402  (bench/)

READY = 'profile_drops: ready'


def numba_name(symbol: str) -> str:
    """lg_ros.model.bathe._solve from numba's mangled _ZN6lg_ros5model5bathe6_solveB4v1...;
    any other symbol as it is."""
    if not symbol.startswith('_ZN'):
        return symbol
    parts, i = [], 3
    while i < len(symbol) and symbol[i].isdigit():
        j = i
        while symbol[j].isdigit():
            j += 1
        length = int(symbol[i:j])
        parts.append(symbol[j:j + length])
        i = j + length
    return '.'.join(parts) or symbol


def _perf_map_lines(dispatchers) -> list[str]:
    """perf's JIT map (start size name, hex) of every function the dispatchers compiled."""
    entries = set()
    for dispatcher in dispatchers:
        for compiled in dispatcher.overloads.values():
            library = compiled.library
            module = getattr(library, '_final_module', None)
            if module is None:
                continue
            for function in module.functions:
                if not function.is_declaration:
                    address = library.get_pointer_to_function(function.name)
                    if address:
                        entries.add((address, function.name))
    ordered = sorted(entries)
    ends = [address for address, _ in ordered[1:]] + [ordered[-1][0] + 4096]
    return [f'{address:x} {min(end - address, 1 << 20):x} {name}'
            for (address, name), end in zip(ordered, ends)]


def child(args) -> None:
    """Compile, write the perf map, say READY, wait for perf, then run the batch."""
    import gc

    import numpy as np
    from numba.core.registry import CPUDispatcher

    from lg_ros.model import DESIGN_V0, draw_designs, load_gear_params
    from lg_ros.model import drop as drop_api
    from lg_ros.model import integrator as core
    params = load_gear_params().replace(V0=DESIGN_V0)
    designs = draw_designs(args.designs, args.seed)
    metrics = np.empty((args.designs, core.N_METRICS))
    status = np.empty(args.designs, dtype=np.int64)
    drop_api._run_batch(params, args.model, designs, args.tire, metrics, status)
    dispatchers = [obj for obj in gc.get_objects() if isinstance(obj, CPUDispatcher)]
    Path(f'/tmp/perf-{os.getpid()}.map').write_text('\n'.join(_perf_map_lines(dispatchers)) + '\n')
    del dispatchers
    # The compile left millions of objects behind; collections that walk them would show
    # up as a cost that a cached run does not have.
    gc.collect()
    gc.freeze()
    print(READY, flush=True)
    sys.stdin.readline()             # perf is attached
    cpu0 = time.process_time()
    for _ in range(args.rounds):
        drop_api._run_batch(params, args.model, designs, args.tire, metrics, status)
    cpu = time.process_time() - cpu0
    trials = float(metrics[:, core.M_TRIALS].sum()) * args.rounds
    print(f'{args.rounds} rounds of {args.designs} drops ({args.model} + {args.tire}, one '
          f'thread): {cpu / (args.rounds * args.designs) * 1e3:.3f} ms CPU per drop, '
          f'{cpu / trials * 1e9:.0f} ns per trial step {load_tag()}',
          flush=True)


def shares(report: str) -> list[tuple[float, str]]:
    """(percent, name) per function from `perf report --stdio --sort sym` output, numba's
    names unmangled, summed where several compiled versions share a name."""
    totals: dict[str, float] = {}
    for line in report.splitlines():
        match = re.match(r'\s*([\d.]+)%\s+\[[.k]\]\s+(\S+)', line)
        if match:
            name = numba_name(match.group(2))
            totals[name] = totals.get(name, 0.0) + float(match.group(1))
    return sorted(((share, name) for name, share in totals.items()), reverse=True)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--designs', type=int, default=512)
    parser.add_argument('--rounds', type=int, default=15)
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--model', default='flexible', choices=['flexible', 'two_mass'])
    parser.add_argument('--tire', default='hybrid')
    parser.add_argument('--top', type=int, default=20, help='functions listed')
    parser.add_argument('--child', action='store_true', help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.designs < 1 or args.rounds < 1:
        parser.error('--designs and --rounds must be at least 1')
    if args.child:
        child(args)
        return 0
    perf = shutil.which('perf')
    if perf is None:
        print('profile_drops: needs perf (Debian: apt install linux-perf)', file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as scratch:
        env = dict(os.environ, NUMBA_CACHE_DIR=scratch, NUMBA_NUM_THREADS='1')
        command = [sys.executable, __file__, '--child', *sys.argv[1:]]
        proc = subprocess.Popen(command, env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                text=True)
        try:
            print('compiling the model afresh (about a minute) ...', flush=True)
            if proc.stdout.readline().strip() != READY:
                print('profile_drops: the batch process failed', file=sys.stderr)
                return 1
            data = Path(scratch) / 'perf.data'
            recorder = subprocess.Popen([perf, 'record', '-q', '-e', 'cpu-clock', '-F', '2000',
                                         '-p', str(proc.pid), '-o', str(data)],
                                        stderr=subprocess.DEVNULL)
            time.sleep(1.0)               # perf attaches
            proc.stdin.write('\n')
            proc.stdin.flush()
            summary = proc.stdout.read()
            proc.wait()
            recorder.wait()
            report = subprocess.run([perf, 'report', '-i', str(data), '--stdio', '--no-children',
                                     '--sort', 'sym', '-g', 'none'], capture_output=True,
                                    text=True, check=True).stdout
        finally:
            if proc.poll() is None:
                proc.kill()
            Path(f'/tmp/perf-{proc.pid}.map').unlink(missing_ok=True)
    print(summary.strip())
    print(f'{"share":>7}  function (inlined callees included)')
    for share, name in shares(report)[:args.top]:
        print(f'{share:6.2f} %  {name}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
