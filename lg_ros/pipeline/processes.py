"""Node processes on a private ROS graph: a free domain id, the environment, start, stop.

`lg pipeline`, the benchmarks and the tests all start nodes through this module:

    domain = private_domain_id()
    env = ros_env(domain)
    node = start_node('simulator_0', [sys.executable, '-m', 'lg_ros.nodes.simulator_node',
                                      *ros_args(remaps={'__node': 'simulator_0'})],
                      env, log_dir / 'simulator_0.log')
    ...; node.kill()                   # SIGKILL by pid, as a crash would end it
    code = node.stop()                 # SIGINT (the node drains), then SIGTERM, SIGKILL

Installed nodes run as `<prefix>/lib/lg_ros/<exe>` (`executable()`, what `ros2 run`
starts). Each process's stdout and stderr go to one log file.
"""
from __future__ import annotations

import fcntl
import os
import random
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

from lg_ros.errors import LgError

PACKAGE = 'lg_ros'
# [s] after SIGINT before a node is escalated to SIGTERM: longer than the recorder's
# drain_timeout (30 s), so a recorder that drains for all of it still closes its bag itself
STOP_TIMEOUT = 60.0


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
    """A ROS_DOMAIN_ID (1..200) that no DDS participant on this host is using right now,
    reserved for this process's lifetime against other lg_ros processes on the host.

    Two graphs on one domain see each other's services and topics: a run would evaluate
    on, and record, another run's simulators. A Fast DDS participant of domain d binds UDP
    port 7410 + 250*d + 2*i (i = its participant index), so a domain whose first ports are
    all free has nobody on it. Its nodes bind those ports only seconds later, so a run
    started meanwhile would see the domain free too: the reservation (an advisory lock on
    a file per domain, released by the kernel when the process exits) closes that window.
    """
    candidates = list(range(1, 201))
    random.SystemRandom().shuffle(candidates)
    for domain in candidates:
        if (all(_udp_port_free(7410 + 250 * domain + k) for k in range(0, 16, 2))
                and _reserve(domain)):
            return domain
    raise LgError('every ROS_DOMAIN_ID from 1 to 200 has DDS participants on this host')


_RESERVED: dict[int, int] = {}   # domain -> the open file whose lock reserves it


def _reserve(domain: int) -> bool:
    if domain in _RESERVED:
        return False
    path = Path(tempfile.gettempdir()) / f'lg_ros-ros-domain-{domain}.lock'
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        return False
    _RESERVED[domain] = fd
    return True


def release_domain_id(domain: int) -> None:
    """Ends this process's reservation of `domain` (from private_domain_id), if it has one."""
    fd = _RESERVED.pop(domain, None)
    if fd is not None:
        os.close(fd)


def _udp_port_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        try:
            probe.bind(('0.0.0.0', port))
        except OSError:
            return False
    return True


def ros_env(domain_id: int, base: Mapping[str, str] | None = None) -> dict[str, str]:
    """Environment of a private, loopback-only ROS graph (no static peers)."""
    env = dict(os.environ if base is None else base)
    env['ROS_DOMAIN_ID'] = str(domain_id)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.pop('ROS_STATIC_PEERS', None)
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


class NodeProcess:
    """One node process, started by `start_node`; its stdout and stderr go to `log_path`."""

    def __init__(self, name: str, popen: subprocess.Popen, log_path: Path, log) -> None:
        self.name, self.popen, self.log_path, self._log = name, popen, log_path, log

    @property
    def pid(self) -> int:
        return self.popen.pid

    @property
    def returncode(self) -> int | None:
        return self.popen.poll()

    def running(self) -> bool:
        return self.popen.poll() is None

    alive = running

    def kill(self) -> None:
        """SIGKILL, as a crash would end it; waits for the exit."""
        if self.running():
            os.kill(self.pid, signal.SIGKILL)
        self.popen.wait(timeout=10)

    def paused(self) -> bool:
        """Stopped by a signal (SIGSTOP, SIGTSTP) or at a debugger's breakpoint: it runs
        nothing, a SIGINT included, until it is continued."""
        try:
            stat = Path(f'/proc/{self.pid}/stat').read_text()
        except OSError:
            return False
        return stat[stat.rindex(')') + 2] in 'Tt'      # the state, after '(comm) '

    def stop(self, timeout: float = STOP_TIMEOUT,
             give_up: Callable[[], bool] = lambda: False) -> int:
        """SIGINT (the node drains and flushes), then SIGTERM, then SIGKILL; the exit code.
        `give_up()`, asked every 0.1 s while it drains, true: SIGKILL at once."""
        if self.popen.poll() is None:
            self.popen.send_signal(signal.SIGINT)
            if self._drain(timeout, give_up):
                self.popen.kill()
        for signum in (signal.SIGTERM, signal.SIGKILL):
            if self.popen.poll() is not None:
                break
            self.popen.send_signal(signum)
            try:
                self.popen.wait(5.0)
            except subprocess.TimeoutExpired:
                pass
        code = self.popen.wait()
        self.close_log()
        return code

    def _drain(self, timeout: float, give_up: Callable[[], bool]) -> bool:
        """Wait up to `timeout` for the exit; True if `give_up()` said to stop waiting."""
        deadline = time.monotonic() + timeout
        while self.popen.poll() is None and time.monotonic() < deadline:
            if give_up():
                return True
            try:
                self.popen.wait(min(0.1, max(0.0, deadline - time.monotonic())))
            except subprocess.TimeoutExpired:
                pass
        return False

    def close_log(self) -> None:
        if not self._log.closed:
            self._log.close()

    def output(self) -> str:
        """The whole log so far."""
        if not self._log.closed:
            self._log.flush()
        try:
            return self.log_path.read_text(errors='replace')
        except OSError:
            return ''

    def log_tail(self, lines: int = 20) -> str:
        return '\n'.join(self.output().splitlines()[-lines:])


def _parent_death_signal() -> Callable[[], None] | None:
    """A function for the child (between fork and exec) that asks Linux for SIGINT when
    the parent dies (PR_SET_PDEATHSIG), so no node outlives its supervisor, even one that
    is SIGKILLed; the node then stops as on Ctrl-C. prctl is looked up here, in the parent:
    the child, forked from a process with threads, must not load libraries."""
    try:
        import ctypes
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None
    prctl.argtypes, prctl.restype = [ctypes.c_int, ctypes.c_ulong], ctypes.c_int
    return lambda: prctl(1, int(signal.SIGINT))      # 1 = PR_SET_PDEATHSIG


def start_node(name: str, command: Sequence[str], env: Mapping[str, str], log: Path, *,
               cwd: str | Path | None = None, append: bool = False,
               own_session: bool = False,
               preexec_fn: Callable[[], None] | None = None) -> NodeProcess:
    """Start `command` as node `name`, its output into the file `log` (appended to, after a
    restart, with `append`). `own_session` puts it in a new session, so a Ctrl-C in the
    terminal reaches only the parent, which then stops its nodes in order; such a node
    also gets SIGINT when its parent dies. `preexec_fn` runs in the child before it starts
    (resource limits)."""
    log = Path(log)
    log.parent.mkdir(parents=True, exist_ok=True)
    handle = open(log, 'ab' if append else 'wb')

    die_with_parent = _parent_death_signal() if own_session else None

    def setup() -> None:
        if die_with_parent is not None:
            die_with_parent()
        if preexec_fn is not None:
            preexec_fn()

    popen = subprocess.Popen(list(command), env=dict(env), cwd=cwd, stdout=handle,
                             stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                             start_new_session=own_session,
                             preexec_fn=setup if (die_with_parent or preexec_fn) else None)
    return NodeProcess(name, popen, log, handle)


def python_node(module: str) -> list[str]:
    """The command that runs a node module from the importable lg_ros
    (`lg_ros.nodes.simulator_node`), or a node script given by its path (a `.py` file)."""
    return [sys.executable, module] if module.endswith('.py') else [sys.executable, '-m', module]
