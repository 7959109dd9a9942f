"""Start lg_ros nodes as separate processes and stop them cleanly (used by `lg pipeline`).

Each node runs as its installed `lib/lg_ros/<exe>` (what `ros2 run lg_ros <exe>` runs),
with `--ros-args`: params files, single parameters and remappings. Stopping sends SIGINT
(the node drains and flushes), then escalates to SIGTERM and SIGKILL after timeouts.
"""
from __future__ import annotations

import os
import random
import signal
import socket
import subprocess
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from lg_ros.errors import LgError

PACKAGE = 'lg_ros'


def executable(name: str) -> Path:
    """<prefix>/lib/lg_ros/<name> through the ament index, as ros2run finds it."""
    from lg_ros.paths import ensure_ament_prefix
    ensure_ament_prefix()
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix
    try:
        prefix = Path(get_package_prefix(PACKAGE))
    except PackageNotFoundError:
        raise LgError(f'{PACKAGE} is not installed in the ament index (run `make install`)'
                      ) from None
    path = prefix / 'lib' / PACKAGE / name
    if not os.access(path, os.X_OK):
        raise LgError(f'{path} is missing or not executable (run `make install`)')
    return path


def private_domain_id() -> int:
    """A ROS_DOMAIN_ID (1..200) that no DDS participant on this host is using right now.

    Two graphs on one domain see each other's services and topics: a run would evaluate
    on, and record, another run's simulators. A Fast DDS participant of domain d binds UDP
    port 7410 + 250*d + 2*i (i = its participant index), so a domain whose first ports are
    all free has nobody on it. A random order keeps concurrent pickers apart.
    """
    candidates = list(range(1, 201))
    random.SystemRandom().shuffle(candidates)
    for domain in candidates:
        if all(_udp_port_free(7410 + 250 * domain + k) for k in range(0, 16, 2)):
            return domain
    raise LgError('every ROS_DOMAIN_ID from 1 to 200 has DDS participants on this host')


def _udp_port_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        try:
            probe.bind(('0.0.0.0', port))
        except OSError:
            return False
    return True


def ros_env(domain_id: int, base: Mapping[str, str] | None = None) -> dict[str, str]:
    """Environment of a private, loopback-only ROS graph."""
    env = dict(os.environ if base is None else base)
    env['ROS_DOMAIN_ID'] = str(domain_id)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.setdefault('AMENT_PREFIX_PATH', sys.prefix)
    env['PYTHONUNBUFFERED'] = '1'
    return env


def ros_args(params_files: Sequence[str | Path] = (), params: Mapping[str, object] = {},
             remaps: Mapping[str, str] = {}) -> list[str]:
    """`--ros-args` for params files, `-p name:=value` (YAML values) and `-r from:=to`."""
    args = ['--ros-args']
    for path in params_files:
        args += ['--params-file', str(path)]
    for name, value in params.items():
        args += ['-p', f'{name}:={_yaml_value(value)}']
    for source, target in remaps.items():
        args += ['-r', f'{source}:={target}']
    return args


def _yaml_value(value: object) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, str):
        return "''" if value == '' else value
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(_yaml_value(v) if not isinstance(v, str) else f"'{v}'"
                               for v in value) + ']'
    return str(value)


@dataclass
class NodeProcess:
    """One node process; its stdout and stderr go to `log_path`."""

    name: str
    popen: subprocess.Popen
    log_path: Path
    _log: object = field(default=None, repr=False)

    @property
    def pid(self) -> int:
        return self.popen.pid

    def running(self) -> bool:
        return self.popen.poll() is None

    def stop(self, timeout: float = 30.0) -> int:
        """SIGINT, then SIGTERM, then SIGKILL; return the exit code."""
        for signum, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 5.0),
                             (signal.SIGKILL, 5.0)):
            if self.popen.poll() is not None:
                break
            self.popen.send_signal(signum)
            try:
                self.popen.wait(wait)
            except subprocess.TimeoutExpired:
                continue
        code = self.popen.wait()
        if self._log is not None:
            self._log.close()
        return code

    def log_tail(self, lines: int = 20) -> str:
        try:
            return '\n'.join(self.log_path.read_text(errors='replace').splitlines()[-lines:])
        except OSError:
            return ''


def start_node(name: str, command: Sequence[str], env: Mapping[str, str],
               log_dir: Path) -> NodeProcess:
    log_dir.mkdir(parents=True, exist_ok=True)
    log_path = log_dir / f'{name}.log'
    log = open(log_path, 'w')
    popen = subprocess.Popen(list(command), env=dict(env), stdout=log,
                             stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    return NodeProcess(name, popen, log_path, log)
