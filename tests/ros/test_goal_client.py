"""lg pipeline's goal client against a real Optimise action server on the test's graph.

The server here is rclpy's own, in this process; the fault is injected in it: the answer to
a result request can be lost between nodes (ros2/rclcpp#1757), and a client that asked once
would then wait for ever beside a live, heartbeating optimiser.
"""
from __future__ import annotations

import os
import time

import pytest

from lg_ros.errors import LgError
from lg_ros.pipeline.goal_client import RESEND, GoalClient


def _server(ros):
    """An Optimise server at /landing_gear/optimise whose goals succeed after a second with
    7 evaluations (a goal that ended before the client heard it accepted would leave the
    client no status to go by; the optimiser's goals run for seconds at the least)."""
    from rclpy.action import ActionServer
    from rclpy.callback_groups import ReentrantCallbackGroup
    from lg_interfaces.action import Optimise

    def execute(goal_handle):
        time.sleep(1.0)
        goal_handle.succeed()
        return Optimise.Result(evaluations=7, success=True)

    return ActionServer(ros.node, Optimise, '/landing_gear/optimise', execute,
                        callback_group=ReentrantCallbackGroup())


@pytest.fixture
def optimise_server(ros):
    """_server, whose first `unanswered` result requests get no answer; `requests` counts
    them."""
    server = _server(ros)
    server.requests = 0
    server.unanswered = 0
    answer = server._execute_get_result_request

    async def get_result(request):
        server.requests += 1
        if server.requests <= server.unanswered:
            return                      # the answer that never reaches the client
        await answer(request)

    server._execute_get_result_request = get_result
    yield server
    server.destroy()


def _optimise(client: GoalClient, timeout: float):
    from lg_interfaces.action import Optimise
    deadline = time.monotonic() + timeout

    def check() -> None:
        if time.monotonic() > deadline:
            raise LgError(f'no result within {timeout:.0f} s')

    return client.optimise(Optimise.Goal(), lambda feedback: None, check, lambda: 0, 60.0)


@pytest.mark.parametrize('lost', [0, 2])
def test_a_lost_result_answer_is_asked_for_again(optimise_server, lost):
    optimise_server.unanswered = lost
    client = GoalClient(int(os.environ['ROS_DOMAIN_ID']))
    try:
        started = time.monotonic()
        result = _optimise(client, 30.0 + lost * RESEND)
        took = time.monotonic() - started
    finally:
        client.close()
    assert result.evaluations == 7 and result.success
    assert optimise_server.requests == lost + 1
    assert took < 20.0 + lost * (RESEND + 2.0)


def test_a_result_the_server_no_longer_holds_is_an_error(ros):
    """A server that answers STATUS_UNKNOWN to every result request (it has dropped the goal):
    a clear error, not a wait for ever."""
    from lg_interfaces.action import Optimise
    server = _server(ros)

    async def get_result(request):
        request_header, _ = request
        response = Optimise.Impl.GetResultService.Response()     # status STATUS_UNKNOWN
        with server._lock:
            server._handle.send_result_response(request_header, response)

    server._execute_get_result_request = get_result
    client = GoalClient(int(os.environ['ROS_DOMAIN_ID']))
    try:
        with pytest.raises(LgError, match='no longer holds the goal'):
            _optimise(client, 60.0)
    finally:
        client.close()
        server.destroy()
