"""Fixtures of the ROS tests: a private ROS graph per pytest run, node processes, a client.

Every pytest run gets its own ROS_DOMAIN_ID (one no DDS participant on this host is using)
with discovery limited to localhost, set here before any rclpy init and inherited by every
node process started. Node processes run from the source tree (`python -m
lg_ros.nodes.<node>`); the pipeline run starts the installed executables (`installed` runs
`make install` once per session; `make test` has just done it anyway) with the source tree
first on PYTHONPATH, and tests/ros/test_ros2run.py runs the installed copy alone.
`pipeline_run` is the end-to-end run whose bag other tests (tests/ros/test_report*.py) reuse.
"""
from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from lg_ros.cli.node_processes import private_domain_id  # noqa: E402 - light, no rclpy

# A domain no other graph on this host uses (other test runs, pipelines): see
# private_domain_id. LG_TEST_DOMAIN_ID pins it.
os.environ['ROS_DOMAIN_ID'] = os.environ.get('LG_TEST_DOMAIN_ID') or str(private_domain_id())
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('AMENT_PREFIX_PATH', sys.prefix)

REPO = Path(__file__).resolve().parents[2]


def node_env() -> dict[str, str]:
    env = dict(os.environ, PYTHONUNBUFFERED='1')
    env['PYTHONPATH'] = os.pathsep.join(filter(None, [str(REPO), env.get('PYTHONPATH')]))
    return env


class Proc:
    """A node process started by a test; stop() is SIGINT, then escalation."""

    def __init__(self, args: list[str], log: Path) -> None:
        self.log_path = log
        self._log = open(log, 'w')
        self.popen = subprocess.Popen(args, cwd=REPO, env=node_env(), stdout=self._log,
                                      stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)

    @property
    def pid(self) -> int:
        return self.popen.pid

    def stop(self, timeout: float = 30.0) -> int:
        from lg_ros.cli.node_processes import NodeProcess
        return NodeProcess('test', self.popen, self.log_path, self._log).stop(timeout)

    def output(self) -> str:
        self._log.flush()
        return self.log_path.read_text(errors='replace')


@pytest.fixture
def start_node(tmp_path):
    """start_node('simulator_node', '-p', 'x:=1', ...) -> Proc, stopped at teardown."""
    procs: list[Proc] = []

    def start(node: str, *ros_args: str) -> Proc:
        args = [sys.executable, '-m', f'lg_ros.nodes.{node}']
        if ros_args:
            args += ['--ros-args', *ros_args]
        proc = Proc(args, tmp_path / f'{node}-{len(procs)}.log')
        procs.append(proc)
        return proc

    yield start
    for proc in procs:
        proc.stop()


class RosClient:
    """An rclpy node in this process, spun by a MultiThreadedExecutor thread."""

    def __init__(self) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import MultiThreadedExecutor
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(f'lg_test_{os.getpid()}', context=self.context)
        self.executor = MultiThreadedExecutor(num_threads=4, context=self.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def client(self, srv_type, name: str, timeout: float = 60.0):
        client = self.node.create_client(srv_type, name)
        if not client.wait_for_service(timeout_sec=timeout):
            raise TimeoutError(f'{name} did not come up within {timeout} s')
        return client

    def call(self, client, request, timeout: float = 300.0):
        future = client.call_async(request)
        deadline = time.monotonic() + timeout
        while not future.done():
            if time.monotonic() > deadline:
                raise TimeoutError(f'{client.srv_name}: no answer within {timeout} s')
            time.sleep(0.005)
        return future.result()

    def close(self) -> None:
        import rclpy
        self.executor.shutdown()
        self.thread.join(timeout=10)
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


@pytest.fixture(scope='session')
def ros():
    client = RosClient()
    yield client
    client.close()


@pytest.fixture(scope='session')
def installed():
    """lg_ros installed the colcon way into the venv (lib/lg_ros/<exe>, ament index)."""
    subprocess.run(['make', '-s', 'install'], cwd=REPO, check=True, stdout=subprocess.DEVNULL)
    return Path(sys.prefix)


@pytest.fixture(scope='session')
def pipeline_run(installed, tmp_path_factory):
    """One quick `lg pipeline` run: 3 node processes, an Optimise goal, a bag.

    Returns a PipelineRun with at least `.bag_dir` and `.result` (the Optimise result).
    """
    return run_quick_pipeline('e2e', tmp_path_factory.mktemp('bags'))


def run_quick_pipeline(run_name: str, bags: Path, **options):
    """`lg pipeline` on the quick SCM config, with the installed executables importing lg_ros
    from the source tree: the code under test, the same as this process compares the bag
    with (and one numba cache for both)."""
    from lg_ros.cli.pipeline import PipelineOptions, run_pipeline
    options = PipelineOptions.from_config(
        REPO / 'config' / 'pipeline.yaml', run_name=run_name, bags_dir=bags,
        scm_config=REPO / 'tests' / 'ros' / 'scm_quick.yaml', progress=False, **options)
    saved = os.environ.get('PYTHONPATH')
    os.environ['PYTHONPATH'] = node_env()['PYTHONPATH']
    try:
        return run_pipeline(options)
    finally:
        if saved is None:
            os.environ.pop('PYTHONPATH')
        else:
            os.environ['PYTHONPATH'] = saved
