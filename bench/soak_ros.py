"""Soak the simulator's evaluate service: concurrent clients for a fixed time, then figures.

Starts one simulator_node process, then --clients client nodes (one thread each, in this
process) send EvaluateDesigns requests of --batch random Table-3 designs back to back for
--seconds. Reports requests served and failed (no answer within --timeout, or a malformed
answer), latency p50/p99, and the simulator's resident memory (VmRSS from /proc) at the
start and the end, so a leak shows. Beside it, in the same run: one in-process
evaluate_designs call of the same batch size, the floor a request cannot beat.

    .venv/bin/python bench/soak_ros.py [--seconds 30] [--clients 4] [--batch 8]
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from lg_ros.pipeline.processes import private_domain_id, python_node, ros_env, start_node
from lg_ros.model import draw_designs, evaluate_designs, load_gear_params
from lg_ros.paths import ensure_ament_prefix


def vm_rss_mib(pid: int) -> float:
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        if line.startswith('VmRSS:'):
            return int(line.split()[1]) / 1024.0
    return float('nan')


def client_loop(context, index: int, args, stop_at: float, stats: dict, lock) -> None:
    import rclpy
    from lg_interfaces.srv import EvaluateDesigns
    from rclpy.executors import SingleThreadedExecutor

    node = rclpy.create_node(f'soak_client_{index}', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    client = node.create_client(EvaluateDesigns, '/landing_gear/simulator/evaluate')
    rng = np.random.default_rng(index)
    try:
        while time.monotonic() < stop_at:
            designs = draw_designs(args.batch, rng)
            sent = time.perf_counter()
            future = client.call_async(EvaluateDesigns.Request(designs=designs.ravel().tolist(),
                                                               n_designs=args.batch))
            executor.spin_until_future_complete(future, timeout_sec=args.timeout)
            latency = time.perf_counter() - sent
            response = future.result() if future.done() else None
            good = response is not None and len(response.ok) == args.batch
            with lock:
                stats['latency' if good else 'failed'].append(latency)
            if not good:
                client.remove_pending_request(future)
    finally:
        executor.shutdown()
        node.destroy_node()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seconds', type=float, default=30.0, help='soak duration')
    parser.add_argument('--clients', type=int, default=4, help='concurrent client nodes')
    parser.add_argument('--batch', type=int, default=8, help='designs per request')
    parser.add_argument('--timeout', type=float, default=60.0, help='[s] per request')
    args = parser.parse_args()
    ensure_ament_prefix()
    import rclpy
    from lg_interfaces.srv import EvaluateDesigns

    params = load_gear_params()
    batch = draw_designs(args.batch, 0)
    evaluate_designs(params, batch[:1])
    started = time.perf_counter()
    evaluate_designs(params, batch)
    in_process = time.perf_counter() - started

    domain = private_domain_id()
    env = ros_env(domain)
    os.environ.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    with tempfile.TemporaryDirectory(prefix='soak_') as logs:
        sim = start_node('simulator', python_node('lg_ros.nodes.simulator_node'), env,
                         Path(logs) / 'simulator.log')
        context = rclpy.Context()
        rclpy.init(context=context)
        try:
            probe = rclpy.create_node('soak_probe', context=context)
            ready = probe.create_client(EvaluateDesigns, '/landing_gear/simulator/evaluate')
            if not ready.wait_for_service(timeout_sec=120):
                print(sim.log_tail(), file=sys.stderr)
                return 1
            # The service is listed while the node still compiles its model: the first
            # answer (an empty request) marks the end of the warm-up; memory is taken after.
            from rclpy.executors import SingleThreadedExecutor
            warm = SingleThreadedExecutor(context=context)
            warm.add_node(probe)
            first = ready.call_async(EvaluateDesigns.Request(designs=[], n_designs=0))
            warm.spin_until_future_complete(first, timeout_sec=600)
            warm.shutdown()
            if not first.done():
                print('simulator never answered\n' + sim.log_tail(), file=sys.stderr)
                return 1
            rss_start = vm_rss_mib(sim.pid)
            stats = {'latency': [], 'failed': []}
            lock = threading.Lock()
            stop_at = time.monotonic() + args.seconds
            threads = [threading.Thread(target=client_loop,
                                        args=(context, i, args, stop_at, stats, lock))
                       for i in range(args.clients)]
            soak_started = time.monotonic()
            for t in threads:
                t.start()
            for t in threads:
                t.join()
            wall = time.monotonic() - soak_started
            rss_end = vm_rss_mib(sim.pid)
            alive = sim.running()
            probe.destroy_node()
        finally:
            rclpy.try_shutdown(context=context)
            sim.stop()
    lat = np.array(stats['latency'])
    served, failed = len(lat), len(stats['failed'])
    print(f'soak: {args.clients} clients x {args.batch}-design requests for {wall:.1f} s, '
          f'{os.cpu_count()} cores')
    print(f'  requests served {served}, failed {failed}; {served * args.batch / wall:.1f} designs/s')
    if served:
        print(f'  latency p50 {np.percentile(lat, 50) * 1e3:.0f} ms, '
              f'p99 {np.percentile(lat, 99) * 1e3:.0f} ms, max {lat.max() * 1e3:.0f} ms '
              f'(reference: in-process evaluate_designs of {args.batch} designs '
              f'{in_process * 1e3:.0f} ms)')
    print(f'  simulator VmRSS {rss_start:.1f} MiB at start, {rss_end:.1f} MiB at end '
          f'({rss_end - rss_start:+.1f} MiB); still running: {alive}')
    return 0 if failed == 0 and alive else 1


if __name__ == '__main__':
    raise SystemExit(main())
