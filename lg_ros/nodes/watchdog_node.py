"""watchdog_node: kill an lg_ros node on this host whose heartbeat has gone silent.

Every lg_ros node reports on /diagnostics once a second from a thread of its own, naming
its process (host, pid, start time: `diagnostics`). A node silent for `hang_timeout` is
stopped or stalled (a deadlock, a debugger, a machine swapping), not busy: this node
SIGKILLs its process, so that whatever started it starts it again (`respawn` under ros2
launch: launch/pipeline.launch.py; systemd's Restart=). `lg pipeline` has the same watchdog
built in. Only a process on this host is killed, and only the very process that reported
(its pid with the same start time), never a later one that was given its pid. A node is
watched from its first report on; once killed, it is watched again when it reports again.
Reports that do not name their process (other ROS nodes' statuses on /diagnostics) are not
watched: nothing says which process to kill, and such a node may report only now and then.
Its own health, with what it killed, goes to /diagnostics too.

    ros2 run lg_ros watchdog_node --ros-args -p hang_timeout:=10.0
"""
from __future__ import annotations

import os
import signal

from rclpy.node import Node

from lg_ros.nodes.diagnostics import ERROR, OK, Health, NodeDiagnostics, process_identity
from lg_ros.nodes.heartbeats import HEARTBEAT_PERIOD, Heartbeats
from lg_ros.nodes.parameters import Param, check, declare, on_set
from lg_ros.nodes.runner import run_node

PARAMS = [
    Param('hang_timeout', 10.0, '[s] a node silent this long on /diagnostics is hung: killed'),
]


IDENTITY_KEYS = frozenset(process_identity())   # what a report names its process by


class WatchdogNode(Node):

    def __init__(self, *, context=None) -> None:
        super().__init__('watchdog', namespace='/landing_gear', context=context)
        values = declare(self, PARAMS)
        self.hang_timeout = self._checked(values)
        self.host = process_identity()['host']
        self.heartbeats = Heartbeats(self)
        self.killed: dict[str, float] = {}       # node -> when its last report arrived
        self.kills = 0
        self.last_error = ''
        self.create_timer(HEARTBEAT_PERIOD / 2, self.check)
        on_set(self, PARAMS, lambda values: setattr(self, 'hang_timeout', self._checked(values)))
        self.diagnostics = NodeDiagnostics(self, self._health)
        self.get_logger().info(f'killing nodes on {self.host} silent for {self.hang_timeout:g} s')

    @staticmethod
    def _checked(values: dict) -> float:
        shortest = 3 * HEARTBEAT_PERIOD
        check(values, [('hang_timeout', lambda v: shortest <= v < float('inf'),
                        f'a time >= {shortest:g} s (three heartbeats)')])
        return float(values['hang_timeout'])

    def check(self) -> None:
        """Kill every node silent for hang_timeout whose process is on this host."""
        for name in self._watched():
            heard = self.heartbeats.heard(name)
            silent = self.heartbeats.silent_for(name)
            if silent is None or silent < self.hang_timeout \
                    or self.killed.get(name) == heard:
                continue
            self.killed[name] = heard              # its next report is a new process's
            self._kill(name, self.heartbeats.values(name), silent)

    def _watched(self) -> list[str]:
        """Every node but this one whose latest report names its process."""
        me = self.get_fully_qualified_name()
        return [name for name in self.heartbeats.names() if name != me
                and IDENTITY_KEYS <= self.heartbeats.values(name).keys()]

    def _kill(self, name: str, reported: dict[str, str], silent: float) -> None:
        if reported.get('host') != self.host or not reported.get('pid', '').isdigit():
            self.last_error = (f'{name} is silent for {silent:.0f} s, but runs on '
                               f'{reported.get("host") or "an unknown host"}: not killed')
            self.get_logger().warning(self.last_error)
            return
        pid = int(reported['pid'])
        if process_identity(pid)['process_start'] != reported.get('process_start'):
            return                                 # it has exited on its own
        os.kill(pid, signal.SIGKILL)
        self.kills += 1
        self.get_logger().warning(f'{name} (pid {pid}) hung: no heartbeat for {silent:.0f} s, '
                                  'killed')

    def _health(self) -> Health:
        watched = self._watched()
        return Health(level=ERROR if self.last_error else OK,
                      message=f'watching {len(watched)} nodes; {self.kills} killed as hung',
                      values={'watched': len(watched), 'killed': self.kills,
                              'hang_timeout': self.hang_timeout, 'last_error': self.last_error})

    def on_shutdown(self, executor) -> None:
        self.diagnostics.final_report()


def main(args: list[str] | None = None) -> int:
    return run_node(WatchdogNode, args, name='watchdog_node')


if __name__ == '__main__':
    raise SystemExit(main())
