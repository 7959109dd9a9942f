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

import fcntl
import os
import subprocess
import sys
from pathlib import Path

import pytest

from lg_ros.pipeline.processes import private_domain_id
from support import REPO
from support.ros_nodes import RosClient, run_quick_pipeline, start_process

# A domain no other graph on this host uses (other test runs and their workers, pipelines):
# see private_domain_id. LG_TEST_DOMAIN_ID pins it, plus the worker's number (gw1: +1).
if os.environ.get('LG_TEST_DOMAIN_ID'):
    os.environ['ROS_DOMAIN_ID'] = str(int(os.environ['LG_TEST_DOMAIN_ID'])
                                      + int(os.environ.get('PYTEST_XDIST_WORKER', 'gw0')[2:]))
else:
    os.environ['ROS_DOMAIN_ID'] = str(private_domain_id())
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('AMENT_PREFIX_PATH', sys.prefix)


@pytest.fixture
def start_node(tmp_path):
    """start_node('simulator_node', '-p', 'x:=1', ...) -> NodeProcess, stopped at teardown."""
    procs: list = []

    def start(node: str, *ros_args: str):
        args = [sys.executable, '-m', f'lg_ros.nodes.{node}']
        if ros_args:
            args += ['--ros-args', *ros_args]
        proc = start_process(args, tmp_path / f'{node}-{len(procs)}.log')
        procs.append(proc)
        return proc

    yield start
    for proc in procs:
        proc.stop()


@pytest.fixture(scope='session')
def ros():
    client = RosClient()
    yield client
    client.close()


@pytest.fixture(scope='session')
def installed():
    """lg_ros installed the colcon way into the venv (lib/lg_ros/<exe>, ament index).

    pytest-xdist's workers each ask: they take turns, and the first one's install serves
    the rest of the run."""
    run = os.environ.get('PYTEST_XDIST_TESTRUNUID', '')
    (REPO / 'build').mkdir(exist_ok=True)
    with open(REPO / 'build' / '.test-install.lock', 'a+') as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        lock.seek(0)
        if not run or lock.read() != run:
            subprocess.run(['make', '-s', 'install'], cwd=REPO, check=True,
                           stdout=subprocess.DEVNULL)
            lock.truncate(0)
            lock.write(run)
    return Path(sys.prefix)


@pytest.fixture(scope='session')
def pipeline_run(installed, tmp_path_factory):
    """One quick `lg pipeline` run: 3 node processes, an Optimise goal, a bag.

    Returns a PipelineRun with at least `.bag_dir` and `.result` (the Optimise result).
    """
    return run_quick_pipeline('e2e', tmp_path_factory.mktemp('bags'))
