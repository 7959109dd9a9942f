"""What the ROS graph lists now: the EvaluateDesigns services under a namespace, and the
server processes behind one service."""
from __future__ import annotations

import time

EVALUATE_TYPE = 'lg_interfaces/srv/EvaluateDesigns'


def discover_evaluate_services(node, namespace: str) -> list[str]:
    """Sorted names of the EvaluateDesigns services at or below `namespace`."""
    prefix = namespace.rstrip('/') + '/'
    return sorted(name for name, types in node.get_service_names_and_types()
                  if EVALUATE_TYPE in types and name.startswith(prefix))


def server_instances(node, service: str) -> frozenset[bytes]:
    """The endpoint GIDs of the readers of `service`'s request topic: one per server.

    A server SIGKILLed and restarted under the same name keeps the service listed (DDS
    drops the dead process only when its participant lease runs out, about 20 s), but the
    new process shows up at once as a GID not seen before; requests sent before it
    appeared never reach it. Empty on an rmw that names service topics otherwise (the
    Fast DDS and Cyclone DDS rmws use rq/<service>Request)."""
    topic = 'rq' + node.resolve_service_name(service) + 'Request'
    return frozenset(bytes(info.endpoint_gid) for info in
                     node.get_subscriptions_info_by_topic(topic, no_mangle=True))


class RestartWatch:
    """Whether a new server process has appeared behind `service` since this was made (a
    restart the graph alone does not show, see `server_instances`); the graph is read at
    most every `period` s."""

    def __init__(self, node, service: str, period: float = 0.25) -> None:
        self._node, self._service, self._period = node, service, period
        self._known = server_instances(node, service)
        self._next_look = time.monotonic() + period

    def restarted(self) -> bool:
        now = time.monotonic()
        if now < self._next_look:
            return False
        self._next_look = now + self._period
        return bool(server_instances(self._node, self._service) - self._known)
