"""Keep a run's node processes alive: restart the ones that die, within a budget.

The supervisor owns the processes of one run. `poll()` (called often by whoever waits on
the run) notices a dead node and, for a node that may be restarted, starts it again under
the same name and command after a backoff delay; every death and restart is logged. A
node that exits with code 2 (a one-line error the user must fix) or keeps dying (more than
`max_restarts` in `window` seconds) ends the run with `NodeFailed`, which names the node
and quotes the end of its log. A node that must not be restarted (the recorder: a new one
would start a new bag) ends the run with `NodeDied`.
"""
from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from lg_ros.errors import LgError
from lg_ros.pipeline.options import RestartPolicy
from lg_ros.pipeline.processes import NodeProcess, start_node

USAGE_ERROR = 2        # the nodes' exit code for bad settings: a restart cannot help


class NodeDied(LgError):
    """A node that is not restarted died."""

    def __init__(self, name: str, code: int | None, log_path: Path, tail: str) -> None:
        super().__init__(f'{name} exited with code {code}')
        self.name, self.code, self.log_path, self.tail = name, code, log_path, tail


class NodeFailed(NodeDied):
    """A node died and will not be restarted again: a bad setting, or restarts exhausted."""

    def __init__(self, name: str, code: int | None, log_path: Path, tail: str,
                 reason: str) -> None:
        super().__init__(name, code, log_path, tail)
        self.args = (f'{name} exited with code {code}; {reason}. Last lines of {log_path}:\n'
                     f'{tail}',)


@dataclass
class _Node:
    command: list[str]
    restartable: bool
    process: NodeProcess | None = None
    starts: int = 0
    deaths: deque = field(default_factory=deque)   # monotonic times of deaths in the window
    restart_at: float | None = None
    stopped: bool = False


class Supervisor:
    """Starts, watches, restarts and stops the named node processes of one run."""

    def __init__(self, env: Mapping[str, str], log_dir: Path, policy: RestartPolicy,
                 log: Callable[[str], None] = print, tail_lines: int = 20) -> None:
        self.env, self.log_dir, self.policy, self.log = dict(env), Path(log_dir), policy, log
        self.tail_lines = tail_lines
        self.nodes: dict[str, _Node] = {}
        self.restarts: list[tuple[str, int | None]] = []   # (node, exit code), in order

    def start(self, name: str, command: Sequence[str], restartable: bool = True) -> NodeProcess:
        """Start node `name`; if it dies, it is started again after its backoff."""
        node = self.nodes[name] = _Node(list(command), restartable)
        return self._launch(name, node)

    def _launch(self, name: str, node: _Node) -> NodeProcess:
        log_path = self.log_dir / f'{name}.log'
        if node.starts:
            with open(log_path, 'a') as log:
                log.write(f'\n--- lg pipeline: restart {node.starts} of {name} ---\n')
        node.process = start_node(name, node.command, self.env, log_path,
                                  append=node.starts > 0, own_session=True)
        node.starts += 1
        node.restart_at = None
        return node.process

    def process(self, name: str) -> NodeProcess:
        return self.nodes[name].process

    def starts(self, name: str) -> int:
        """How often `name` was started: a change means it was restarted."""
        return self.nodes[name].starts

    def pids(self) -> dict[str, int]:
        return {name: n.process.pid for name, n in self.nodes.items()
                if n.process is not None and n.process.running()}

    def poll(self) -> None:
        """Restart what died (after its backoff); raise NodeDied/NodeFailed when a node
        cannot be restarted."""
        now = time.monotonic()
        for name, node in self.nodes.items():
            if node.stopped:
                continue
            if node.restart_at is not None:
                if now >= node.restart_at:
                    self.log(f'lg pipeline: restarting {name}')
                    self._launch(name, node)
                continue
            code = node.process.returncode
            if code is None:
                continue
            node.process.close_log()
            tail = node.process.log_tail(self.tail_lines)
            if not node.restartable:
                raise NodeDied(name, code, node.process.log_path, tail)
            if code == USAGE_ERROR:
                raise NodeFailed(name, code, node.process.log_path, tail,
                                 'a restart would fail the same way')
            window = self.policy.window
            while node.deaths and now - node.deaths[0] > window:
                node.deaths.popleft()
            if len(node.deaths) >= self.policy.max_restarts:
                raise NodeFailed(name, code, node.process.log_path, tail,
                                 f'restarted {len(node.deaths)} times in the last '
                                 f'{window:g} s, giving up')
            delay = min(self.policy.backoff * 2 ** len(node.deaths), self.policy.backoff_max)
            node.deaths.append(now)
            node.restart_at = now + delay
            self.restarts.append((name, code))
            self.log(f'lg pipeline: {name} (pid {node.process.pid}) exited with code {code}; '
                     f'restart {len(node.deaths)} of at most {self.policy.max_restarts} in '
                     f'{window:g} s, in {delay:g} s (log {node.process.log_path})')

    def stop(self, order: Sequence[str], timeout: float,
             timeouts: Mapping[str, float] = {}) -> dict[str, int]:
        """Stop the nodes in `order` (SIGINT, escalating after `timeouts[name]`, else
        `timeout`); their exit codes. A node waiting for its restart is not started again."""
        codes = {}
        for name in order:
            node = self.nodes.get(name)
            if node is None or node.process is None:
                continue
            node.restart_at, node.stopped = None, True
            codes[name] = node.process.stop(timeouts.get(name, timeout))
        return codes
