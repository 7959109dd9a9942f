"""The pipeline's own rclpy node on the run's graph: is it ready, the nodes' heartbeats,
and the Optimise goal.

Nothing here blocks for long: every wait is a loop that calls `check()` between polls
(the supervisor's `poll`, which restarts dead nodes and raises when the run cannot go on).
"""
from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence

from lg_ros.errors import LgError

NAMESPACE = '/landing_gear'
POLL = 0.05            # [s]


RESEND = 5.0           # [s] before a request that may have been lost is sent again


def _answer(results: Sequence) -> object | None:
    """The goal's result from the first answered result request that knew the goal, or None.
    A server answers STATUS_UNKNOWN for a goal it does not hold: it holds one from its
    acceptance until a while after it ended (rclpy's result_timeout, 10 s by default, twice
    RESEND), so then the result is gone."""
    from action_msgs.msg import GoalStatus
    done = [f.result() for f in results if f.done()]
    for response in done:
        if response.status != GoalStatus.STATUS_UNKNOWN:
            return response.result
    if done:
        raise LgError('the optimiser no longer holds the goal, and its result never came')
    return None


def wait_until(ready: Callable[[], object], check: Callable[[], None], timeout: float,
               what: str):
    """Poll `ready()` until it is true (and return it), calling `check()` in between."""
    deadline = time.monotonic() + timeout
    while True:
        check()
        value = ready()
        if value:
            return value
        if time.monotonic() > deadline:
            raise LgError(f'{what} after {timeout:.0f} s')
        time.sleep(POLL)


class GoalClient:
    """An rclpy node in a private context, spun by its own thread."""

    def __init__(self, domain_id: int) -> None:
        import rclpy
        from rclpy.action import ActionClient
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from lg_interfaces.action import Optimise

        from lg_ros.nodes.heartbeats import Heartbeats

        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node('pipeline', namespace=NAMESPACE, context=self.context)
        self.action = ActionClient(self.node, Optimise, 'optimise')
        self.heartbeats = Heartbeats(self.node)
        self.goal_sent_at: float | None = None   # monotonic time of the goal's first sending
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def heard(self, name: str) -> float | None:
        """When node `name` (in the namespace) was last heard on /diagnostics."""
        return self.heartbeats.heard(f'{NAMESPACE}/{name}')

    def reported(self, name: str) -> dict[str, str]:
        """The key/values of node `name`'s latest /diagnostics report ({} if none)."""
        return self.heartbeats.values(f'{NAMESPACE}/{name}')

    def unsubscribed(self, topics: Sequence[str]) -> list[str]:
        """Those of `topics` that nobody subscribes to yet."""
        return [t for t in topics if self.node.count_subscribers(t) < 1]

    def action_ready(self) -> bool:
        return self.action.server_is_ready()

    def wait_for_service(self, service: str, check: Callable[[], None], timeout: float) -> None:
        """Until `service` answers a ping (an empty batch): the model is compiled by then.
        A ping unanswered for `repeat` s is sent again (it may have gone to a dead namesake)."""
        from lg_interfaces.srv import EvaluateDesigns
        client = self.node.create_client(EvaluateDesigns, service)
        ping, sent, repeat = None, 0.0, 5.0

        def answered() -> bool:
            nonlocal ping, sent
            now = time.monotonic()
            if ping is not None and not ping.done() and now - sent > repeat:
                client.remove_pending_request(ping)
                ping = None
            if ping is None and client.service_is_ready():
                ping, sent = client.call_async(EvaluateDesigns.Request()), now
            return ping is not None and ping.done()
        try:
            wait_until(answered, check, timeout, f'{service} not answering')
        finally:
            self.node.destroy_client(client)

    def optimise(self, goal, on_feedback, check: Callable[[], None],
                 optimiser_starts: Callable[[], int], startup_timeout: float):
        """Send `goal` and wait for its result. When the optimiser is restarted (its start
        count changes) the goal is sent again to the new one, which resumes from its state.
        A goal not accepted within `resend` s is sent again: a request sent while the new
        server was not yet matched (or to a killed one DDS still lists) is lost. So can be
        the answer to a result request (ros2/rclcpp#1757): a goal that the status topic
        says has ended, with no result `resend` s later, has its result asked for again."""
        from action_msgs.msg import GoalStatus
        ended = (GoalStatus.STATUS_SUCCEEDED, GoalStatus.STATUS_CANCELED,
                 GoalStatus.STATUS_ABORTED)
        resend = RESEND
        while True:
            generation = optimiser_starts()
            sent: list = []
            last_sent = -resend
            handle = None
            deadline = time.monotonic() + startup_timeout
            while handle is None:
                check()
                if optimiser_starts() != generation:
                    break
                now = time.monotonic()
                if now > deadline:
                    raise LgError(f'the optimiser did not accept the goal after '
                                  f'{startup_timeout:.0f} s')
                if now - last_sent >= resend and self.action.server_is_ready():
                    sent.append(self.action.send_goal_async(goal, feedback_callback=on_feedback))
                    last_sent = now
                    if self.goal_sent_at is None:
                        self.goal_sent_at = now
                accepted = [f.result() for f in sent if f.done() and f.result().accepted]
                if accepted:
                    handle = accepted[0]
                elif sent and all(f.done() for f in sent) and now - last_sent > 1.0 \
                        and any(not f.result().accepted for f in sent):
                    raise LgError('the optimiser rejected the goal')
                time.sleep(POLL)
            if handle is None:
                continue                              # restarted before it accepted
            results = [handle.get_result_async()]
            asked = time.monotonic()
            try:
                while optimiser_starts() == generation:
                    answer = _answer(results)
                    if answer is not None:
                        return answer
                    check()
                    now = time.monotonic()
                    if handle.status in ended and now - asked >= resend:
                        results.append(handle.get_result_async())
                        asked = now
                    time.sleep(POLL)
            except BaseException:
                handle.cancel_goal_async()
                raise

    def close(self) -> None:
        import rclpy
        self.executor.shutdown()
        self.thread.join(timeout=10)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
