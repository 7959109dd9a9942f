"""Throughput of sharded evaluation with 1, 2 and 4 simulator processes, and its efficiency.

Every run evaluates the same batch of random Table-3 designs (full 5 s drops) through the
optimiser's ServiceEvaluator, which finds every simulator under /landing_gear and splits
each batch across them by measured speed. Beside
it, in the same run: the same batch through `evaluate_designs` in this process. Parallel
efficiency = throughput(N) / (N * throughput(1)). This machine has os.cpu_count() cores
(shared with whatever else runs), so beyond that many simulators no gain is possible.

    .venv/bin/python bench/bench_scale.py [--designs 256] [--repeats 2] [--simulators 1 2 4]
                                          [--numba-threads 1]

evaluate_designs runs a batch on all cores (numba prange), so with numba's default one
simulator already fills the machine and a second only shares the same cores: its
"efficiency" would be about 1/N by construction. So each simulator gets one numba thread
by default (--numba-threads 1), which shows the scale-out of single-core workers;
--numba-threads 0 leaves numba's default (all cores). The load average is printed beside
every figure.
"""
from __future__ import annotations

import argparse
import os
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from lg_ros.pipeline.processes import private_domain_id, python_node, ros_env, start_node
from lg_ros.model import draw_designs, evaluate_designs, load_gear_params
from lg_ros.paths import ensure_ament_prefix


def measure(count: int, batch: np.ndarray, repeats: int, domain: int, log_dir: Path,
            params, numba_threads: int | None) -> float:
    """Best-of-`repeats` designs/s of `batch` over `count` simulator processes."""
    import rclpy
    from rclpy.executors import MultiThreadedExecutor

    from lg_ros.nodes.evaluation import ServiceEvaluator

    env = ros_env(domain)
    if numba_threads:
        env['NUMBA_NUM_THREADS'] = str(numba_threads)
    sims = [start_node(f'simulator_{i}', [*python_node('lg_ros.nodes.simulator_node'),
                                          '--ros-args', '-r', f'__node:=simulator_{i}'],
                       env, log_dir / f'simulator_{i}.log', own_session=True)
            for i in range(count)]
    os.environ.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    rclpy.init()
    executor = MultiThreadedExecutor(num_threads=4)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    try:
        node = rclpy.create_node('bench_scale')
        executor.add_node(node)
        spinner.start()
        evaluator = ServiceEvaluator(node, [], discover_namespace='/landing_gear')
        deadline = time.monotonic() + 120
        while len(evaluator._live()) < count:   # every simulator discovered and serving
            if time.monotonic() > deadline:
                raise RuntimeError(f'only {len(evaluator._live())} of {count} simulators came up')
            time.sleep(0.1)
        evaluator(params, batch[:4 * count])   # warm-up: first answers give the speed estimates
        best = 0.0
        for _ in range(repeats):
            before = dict(evaluator.shares)
            started = time.perf_counter()
            evaluator(params, batch)
            best = max(best, len(batch) / (time.perf_counter() - started))
        shares = sorted((evaluator.shares[k] - before.get(k, 0) for k in evaluator.shares),
                        reverse=True)
        print(f'  {count} simulator(s): last batch shares {shares}', flush=True)
        return best
    finally:
        executor.shutdown()
        rclpy.try_shutdown()
        for sim in sims:
            sim.stop()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--designs', type=int, default=256)
    parser.add_argument('--repeats', type=int, default=2)
    parser.add_argument('--simulators', type=int, nargs='+', default=[1, 2, 4])
    parser.add_argument('--numba-threads', type=int, default=1,
                        help="numba threads per simulator process (default 1; 0 = numba's "
                             'default, all cores)')
    args = parser.parse_args()
    ensure_ament_prefix()
    batch = draw_designs(args.designs, 6)

    params = load_gear_params()
    evaluate_designs(params, batch[:2])  # compile / load numba's cache
    started = time.perf_counter()
    evaluate_designs(params, batch)
    in_process = len(batch) / (time.perf_counter() - started)
    in_process_load = os.getloadavg()[0]

    domain = private_domain_id()
    rates, loads = {}, {}
    with tempfile.TemporaryDirectory(prefix='bench_scale_') as logs:
        for count in args.simulators:
            rates[count] = measure(count, batch, args.repeats, domain, Path(logs), params,
                                   args.numba_threads)
            loads[count] = os.getloadavg()[0]
    base = rates.get(1)
    threads = args.numba_threads or "numba's default (all cores)"
    print(f'\nsharded evaluation, {len(batch)} designs per batch, full 5 s drops, '
          f'{os.cpu_count()} cores, numba threads per simulator: {threads}')
    print(f'{"simulators":>10} {"designs/s":>10} {"speed-up":>9} {"efficiency":>10} {"load":>6}')
    print(f'{"in-process":>10} {in_process:10.1f} {"":>9} {"":>10} {in_process_load:6.2f}'
          '   (evaluate_designs, all threads, reference)')
    for count, rate in rates.items():
        speedup = rate / base if base else float('nan')
        print(f'{count:>10} {rate:10.1f} {speedup:9.2f} {speedup / count:10.2f} {loads[count]:6.2f}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
