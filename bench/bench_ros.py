"""Throughput of the simulator's evaluate service against evaluate_designs in-process.

Both paths evaluate the same designs in batches of 256, alternating batch by batch, so a
change in machine load hits both alike. Target: the service path costs at most 10% over
in-process (the drops dominate; the ROS round trip and the DropResults are the overhead).

    .venv/bin/python bench/bench_ros.py [--batches 4] [--batch-size 256]
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--batches', type=int, default=4)
    parser.add_argument('--batch-size', type=int, default=256)
    args = parser.parse_args()

    from lg_ros.pipeline.processes import private_domain_id, ros_env
    domain = private_domain_id()
    os.environ.update(ros_env(domain))
    import rclpy
    from lg_interfaces.srv import EvaluateDesigns
    from lg_ros.model import draw_designs, evaluate_designs, load_gear_params

    gear = load_gear_params()
    rng = np.random.default_rng(2017)
    batches = [draw_designs(args.batch_size, rng)
               for _ in range(args.batches)]
    env = dict(os.environ, PYTHONPATH=str(REPO))
    sim = subprocess.Popen([sys.executable, '-m', 'lg_ros.nodes.simulator_node'], env=env,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    rclpy.init()
    node = rclpy.create_node('bench_ros')
    executor = rclpy.executors.SingleThreadedExecutor()
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    try:
        client = node.create_client(EvaluateDesigns, '/landing_gear/simulator/evaluate')
        if not client.wait_for_service(timeout_sec=300):
            raise SystemExit('simulator did not come up')
        evaluate_designs(gear, batches[0][:2])          # compile/load both sides first
        call(client, EvaluateDesigns.Request(designs=batches[0][:2].ravel().tolist(),
                                             n_designs=2))
        t_local = t_service = 0.0
        for designs in batches:
            start = time.perf_counter()
            local = evaluate_designs(gear, designs)
            t_local += time.perf_counter() - start
            start = time.perf_counter()
            remote = call(client, EvaluateDesigns.Request(designs=designs.ravel().tolist(),
                                                          n_designs=len(designs)))
            t_service += time.perf_counter() - start
            assert np.array_equal(np.reshape(remote.objectives, (-1, 4)), local.objectives,
                                  equal_nan=True), 'service and in-process results differ'
    finally:
        executor.shutdown()
        spinner.join(timeout=10)
        node.destroy_node()
        rclpy.shutdown()
        sim.send_signal(2)
        sim.wait(timeout=60)
    n = args.batches * args.batch_size
    overhead = 100.0 * (t_service / t_local - 1.0)
    print(f'bench_ros: {n} designs in batches of {args.batch_size}, alternating paths')
    print(f'  {"path":<32} {"designs/s":>10} {"wall [s]":>9}')
    print(f'  {"evaluate_designs (in-process)":<32} {n / t_local:>10.1f} {t_local:>9.2f}')
    print(f'  {"~/evaluate service (ROS 2)":<32} {n / t_service:>10.1f} {t_service:>9.2f}')
    print(f'  service overhead: {overhead:+.1f}% (target <= +10%)')
    return 0


def call(client, request, timeout: float = 600.0):
    future = client.call_async(request)
    deadline = time.monotonic() + timeout
    while not future.done():
        if time.monotonic() > deadline:
            raise TimeoutError('evaluate: no answer')
        time.sleep(0.002)
    return future.result()


if __name__ == '__main__':
    sys.exit(main())
