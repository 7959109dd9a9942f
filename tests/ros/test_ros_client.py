"""support.ros_nodes.RosClient, the in-process client every ROS test shares: its executor
carries on past an entity that fails as it is taken from (a test destroying its action
server mid-take), so one test cannot leave the session's later tests without answers."""
from __future__ import annotations

import time

from support.ros_nodes import RosClient


def _failing_waitable(node):
    """A waitable ready once, whose take fails as a destroyed action server's does (in a
    reentrant group, as test_goal_client's server is)."""
    from rclpy.callback_groups import ReentrantCallbackGroup
    from rclpy.impl.implementation_singleton import rclpy_implementation
    from rclpy.waitable import NumberOfEntities, Waitable

    class DestroyedMidTake(Waitable):
        def __init__(self) -> None:
            super().__init__(ReentrantCallbackGroup())
            self.ready = True

        def __enter__(self) -> None:
            pass

        def __exit__(self, *exc) -> None:
            pass

        def is_ready(self, wait_set) -> bool:
            ready, self.ready = self.ready, False
            return ready

        def take_data(self):
            raise rclpy_implementation.RCLError('action server pointer is invalid (test)')

        async def execute(self, taken_data) -> None:
            pass

        def get_num_entities(self) -> NumberOfEntities:
            return NumberOfEntities()

        def add_to_wait_set(self, wait_set) -> None:
            pass

    return DestroyedMidTake()


def test_the_client_keeps_answering_after_a_take_fails() -> None:
    from rcl_interfaces.srv import GetParameters
    client = RosClient()
    try:
        client.node.add_waitable(_failing_waitable(client.node))
        deadline = time.monotonic() + 30
        while not client.destroyed_mid_take:
            assert time.monotonic() < deadline, 'the failing take never ran'
            time.sleep(0.05)
        own = client.client(GetParameters, f'{client.node.get_fully_qualified_name()}'
                                           '/get_parameters', timeout=30)
        response = client.call(own, GetParameters.Request(names=['use_sim_time']),
                               timeout=30)
        assert [v.bool_value for v in response.values] == [False]
        assert client.thread.is_alive()
    finally:
        client.close()
    assert not client.thread.is_alive()
