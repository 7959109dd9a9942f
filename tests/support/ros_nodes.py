"""ROS test helpers: node processes started by a test, an in-process rclpy client, and
the quick `lg pipeline` run.

The ROS environment (a private ROS_DOMAIN_ID, localhost discovery) is set by
tests/ros/conftest.py before any of this runs; node processes inherit it through
`node_env()`.
"""
from __future__ import annotations

import os
import re
import threading
import time
from pathlib import Path

from lg_ros.pipeline.processes import NodeProcess, start_node
from support import REPO


def node_env() -> dict[str, str]:
    env = dict(os.environ, PYTHONUNBUFFERED='1')
    env['PYTHONPATH'] = os.pathsep.join(filter(None, [str(REPO), env.get('PYTHONPATH')]))
    return env


def start_process(args: list[str], log: Path) -> NodeProcess:
    """A node process started by a test (lg pipeline's harness): `.stop()` is SIGINT, then
    escalation; `.output()` is its log so far."""
    return start_node(log.stem, args, node_env(), log, cwd=REPO)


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
        self.stopping = False
        self.destroyed_mid_take: list[Exception] = []
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        """executor.spin, carried on past an entity that a test destroyed while the executor
        was taking from it: rclpy raises RCLError ("action server pointer is invalid") for
        it in this thread, and a dead spin thread would leave every later test of the
        session without answers."""
        from rclpy.executors import ExternalShutdownException, ShutdownException
        from rclpy.impl.implementation_singleton import rclpy_implementation
        while self.context.ok() and not self.stopping:
            try:
                self.executor.spin_once(timeout_sec=0.1)
            except (ShutdownException, ExternalShutdownException):
                return
            except rclpy_implementation.RCLError as exc:
                self.destroyed_mid_take.append(exc)

    def client(self, srv_type, name: str, timeout: float = 60.0):
        client = self.node.create_client(srv_type, name)
        if not client.wait_for_service(timeout_sec=timeout):
            raise TimeoutError(f'{name} did not come up within {timeout} s')
        return client

    def call(self, client, request, timeout: float = 300.0, resend: float = 30.0):
        """The first answer to `request`, sent again every `resend` s until one comes.

        A server drops a response whose reader it has not matched yet, so a request sent
        soon after discovery can go unanswered on a loaded machine; lg_ros's own clients
        re-send for the same reason."""
        start = time.monotonic()
        futures = [client.call_async(request)]
        while not any(f.done() for f in futures):
            now = time.monotonic()
            if now > start + timeout:
                raise TimeoutError(f'{client.srv_name}: no answer within {timeout} s '
                                   f'({len(futures)} requests)')
            if now > start + resend * len(futures):
                futures.append(client.call_async(request))
            time.sleep(0.005)
        return next(f for f in futures if f.done()).result()

    def close(self) -> None:
        import rclpy
        self.stopping = True
        self.executor.shutdown()
        self.thread.join(timeout=10)
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


class RemoteParameters:
    """The parameter services of one remote node, called as `ros2 param` calls them."""

    def __init__(self, ros, node: str) -> None:
        from rcl_interfaces.srv import GetParameters, SetParameters
        self.ros = ros
        self.set_client = ros.client(SetParameters, f'{node}/set_parameters')
        self.get_client = ros.client(GetParameters, f'{node}/get_parameters')

    def set(self, name: str, value):
        """The SetParametersResult of setting one parameter."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter
        request = SetParameters.Request(parameters=[Parameter(name, value=value)
                                                    .to_parameter_msg()])
        results = self.ros.call(self.set_client, request, timeout=60).results
        assert len(results) == 1
        return results[0]

    def get(self, name: str):
        from rcl_interfaces.srv import GetParameters
        from rclpy.parameter import parameter_value_to_python
        response = self.ros.call(self.get_client, GetParameters.Request(names=[name]), timeout=60)
        return parameter_value_to_python(response.values[0])

    def refused(self, name: str, value, reason: str) -> None:
        before = self.get(name)
        result = self.set(name, value)
        assert not result.successful, f'{name} = {value!r} was accepted'
        assert re.search(reason, result.reason), result.reason
        assert self.get(name) == before


def run_quick_pipeline(run_name: str, bags: Path,
                       scm_config: Path = REPO / 'tests' / 'ros' / 'scm_quick.yaml', log=None,
                       **options):
    """`lg pipeline` on the quick SCM config (or `scm_config`), with the installed
    executables importing lg_ros from the source tree: the code under test, the same as
    this process compares the bag with (and one numba cache for both). `log` takes the
    supervisor's lines (default: stderr)."""
    from lg_ros.pipeline import PipelineOptions, run_pipeline
    options = PipelineOptions.from_config(
        REPO / 'config' / 'pipeline.yaml', run_name=run_name, bags_dir=bags,
        scm_config=scm_config, progress=False, **options)
    saved = os.environ.get('PYTHONPATH')
    os.environ['PYTHONPATH'] = node_env()['PYTHONPATH']
    try:
        return run_pipeline(options, log=log)
    finally:
        if saved is None:
            os.environ.pop('PYTHONPATH')
        else:
            os.environ['PYTHONPATH'] = saved
