"""The heartbeat watchdog on real node processes: a simulator and a recorder started by
`lg pipeline`'s Supervisor, their /diagnostics heard in this process (`Heartbeats`).

- A heartbeat never goes silent through a long drop batch on a loaded machine:
  config/scm.yaml's batch_size (4096 drops) in one request, with two CPU hogs beside it,
  at the default hang_timeout (the request takes about as long). A false restart fails it.
- At the stop, a node slow to drain (a recorder still taking messages) gets its time
  while it beats, longer than hang_timeout; a stopped one (a simulator, SIGSTOPped) is
  killed at once.
- Under ros2 launch, which restarts only what exits, watchdog_node kills a stopped node.
"""
from __future__ import annotations

import os
import re
import signal
import time
from pathlib import Path

import pytest
import yaml

from lg_ros.nodes.diagnostics import FINAL_REPORT_TIMEOUT, HEARTBEAT_PERIOD
from lg_ros.pipeline.options import RestartPolicy
from lg_ros.pipeline.processes import python_node, ros_args
from lg_ros.pipeline.supervisor import Supervisor
from support import REPO
from support.cpu_hogs import cpu_hogs
from support.ros_helpers import (private_domain_id, rclpy_context, ros_env, wait_for,
                                 wait_until_serving)

NAMESPACE = '/landing_gear'
DEFAULT_HANG = yaml.safe_load((REPO / 'config' / 'pipeline.yaml').read_text())['hang_timeout']
BATCH = yaml.safe_load((REPO / 'config' / 'scm.yaml').read_text())['batch_size']
DRAIN = 9.0            # [s] the recorder's drain_timeout: longer than the watchdog's patience
DRAIN_IDLE = 3.0       # [s] its drain_idle: the 20 Hz chatter may pause while this process is
                       # busy stopping the simulator, and 0.5 s of quiet would end the drain
pytestmark = [pytest.mark.timeout(300), pytest.mark.serial]


class Supervised:
    """A recorder and a simulator under a Supervisor that hears their heartbeats."""

    def __init__(self, tmp: Path, domain: int, node, hang_timeout: float) -> None:
        """The recorder drains for at most DRAIN s; the simulator serves."""
        from lg_ros.nodes.heartbeats import Heartbeats
        self.node, self.lines = node, []
        self.heartbeats = Heartbeats(node)
        self.supervisor = Supervisor(
            ros_env(domain), tmp / 'logs', RestartPolicy(),
            log=self.lines.append, hang_timeout=hang_timeout, stop_grace=FINAL_REPORT_TIMEOUT,
            heard=lambda name: self.heartbeats.heard(f'{NAMESPACE}/{name}'))
        self.supervisor.start('recorder', [*python_node('lg_ros.nodes.recorder_node'), *ros_args(
            params={'output_dir': str(tmp / 'bag'), 'drain_timeout': DRAIN,
                    'drain_idle': DRAIN_IDLE})],
            restartable=False)
        self.supervisor.start('simulator', [*python_node('lg_ros.nodes.simulator_node'),
                                            *ros_args(params={'min_subscribers': 1})])
        wait_until_serving(node, f'{NAMESPACE}/simulator/evaluate', 300,
                           self.supervisor.process('simulator').output)

    def call(self, client, request, watch: bool = True, timeout: float = 240.0):
        """The answer, with the supervisor polled (and so watching: `watch`) meanwhile."""
        future = client.call_async(request)
        deadline = time.monotonic() + timeout
        while not future.done():
            assert time.monotonic() < deadline, 'no answer'
            if watch:
                self.supervisor.poll()
            time.sleep(0.05)
        return future.result()


@pytest.fixture
def supervised(tmp_path):
    """supervised(hang_timeout) -> Supervised, on a private domain; stopped at teardown."""
    domain = private_domain_id()
    with rclpy_context(domain) as (context, executor):
        import rclpy
        node = rclpy.create_node('watchdog_test', context=context)
        executor.add_node(node)
        runs: list[Supervised] = []

        def start(hang_timeout: float) -> Supervised:
            runs.append(Supervised(tmp_path, domain, node, hang_timeout))
            return runs[-1]
        try:
            yield start
        finally:
            for run in runs:
                run.supervisor.stop(['watchdog', 'simulator', 'recorder'], 20.0)
            node.destroy_node()


def test_heartbeats_go_on_through_paper_size_batches_beside_two_cpu_hogs(supervised) -> None:
    from lg_interfaces.srv import EvaluateDesigns

    from lg_ros.model import draw_designs
    run = supervised(DEFAULT_HANG)
    client = run.node.create_client(EvaluateDesigns, f'{NAMESPACE}/simulator/evaluate')
    designs = draw_designs(BATCH, 29)
    started = time.monotonic()
    with cpu_hogs(2):
        response = run.call(client, EvaluateDesigns.Request(designs=designs.ravel().tolist(),
                                                            n_designs=BATCH))
    took = time.monotonic() - started
    assert len(response.ok) == BATCH and sum(response.ok) > BATCH // 2
    load = os.getloadavg()[0]
    gaps = run.heartbeats.largest_gaps()
    print(f'\na {BATCH}-drop request took {took:.1f} s beside 2 CPU hogs; longest '
          'heartbeat gaps: ' + ', '.join(
              f'{name.rsplit("/", 1)[-1]} {gap:.2f} s' for name, gap in sorted(gaps.items()))
          + f' [load {load:.2f}]')
    assert not run.supervisor.restarts and not run.lines, run.lines
    assert set(gaps) >= {f'{NAMESPACE}/simulator', f'{NAMESPACE}/recorder'}
    assert max(gaps.values()) < DEFAULT_HANG, gaps


def test_a_node_slow_to_stop_gets_its_time_and_a_stopped_one_does_not(supervised) -> None:
    """A topic published at 20 Hz keeps the recorder draining at the stop until its
    drain_timeout (9 s), beating all the while: longer than the watchdog waits for a silent
    node that stops (hang_timeout 3 s, and its stop grace 5 s), yet it closes its bag and
    exits 0. The simulator, SIGSTOPped, is killed at once."""
    from std_msgs.msg import String
    hang = 3.0
    run = supervised(hang)
    publisher = run.node.create_publisher(String, f'{NAMESPACE}/chatter', 10)
    run.node.create_timer(0.05, lambda: publisher.publish(String(data='still talking')))
    recorder = run.supervisor.process('recorder')
    wait_for(lambda: f'recording {NAMESPACE}/chatter' in recorder.output(), 30,
             'the recorder to subscribe\n' + recorder.output())
    os.kill(run.supervisor.process('simulator').pid, signal.SIGSTOP)
    timed = {}
    for name in ('simulator', 'recorder'):
        started = time.monotonic()
        code = run.supervisor.stop([name], 60.0)[name]
        timed[name] = (code, time.monotonic() - started)
    print(f'\nstopped: the SIGSTOPped simulator in {timed["simulator"][1]:.2f} s, the draining '
          f'recorder in {timed["recorder"][1]:.1f} s [load {os.getloadavg()[0]:.2f}]')
    assert [code for code, _ in timed.values()] == [-signal.SIGKILL, 0], (timed, run.lines)
    assert timed['simulator'][1] < 2.0
    assert DRAIN - 1 < timed['recorder'][1] < DRAIN + 10 and hang + run.supervisor.stop_grace < DRAIN
    (line,) = run.lines
    assert line.startswith('lg pipeline: simulator (pid ') and 'is stopped (SIGSTOP or a ' \
        'debugger); killing it rather than waiting for it to stop' in line, line
    assert 'closed ' in recorder.output()


def test_watchdog_node_kills_a_stopped_node_for_its_supervisor_to_restart(supervised) -> None:
    """What ros2 launch users get (launch/pipeline.launch.py): the supervisor only restarts
    what exits (launch's respawn), and watchdog_node kills the SIGSTOPped simulator once its
    heartbeat has been silent for its hang_timeout (3 s here), so it is restarted."""
    hang = 3.0
    run = supervised(0.0)                          # no watchdog of its own: respawn on exit
    run.supervisor.start('watchdog', [*python_node('lg_ros.nodes.watchdog_node'),
                                      *ros_args(params={'hang_timeout': hang})])
    watchdog = run.supervisor.process('watchdog')
    # It watches what it has heard: both nodes, by its own report.
    wait_for(lambda: run.heartbeats.values(f'{NAMESPACE}/watchdog').get('watched') == '2', 60,
             'the watchdog to hear the nodes')
    victim = run.supervisor.process('simulator')
    os.kill(victim.pid, signal.SIGSTOP)
    stopped_at = time.monotonic()
    wait_for(lambda: run.supervisor.poll() or run.supervisor.starts('simulator') == 2, 30,
             'the restart')
    restarted_after = time.monotonic() - stopped_at
    print(f'\nthe SIGSTOPped simulator was killed by watchdog_node and restarted '
          f'{restarted_after:.1f} s later [load {os.getloadavg()[0]:.2f}]')
    assert victim.returncode == -signal.SIGKILL
    assert re.search(rf'/landing_gear/simulator \(pid {victim.pid}\) hung: no heartbeat for '
                     r'[34] s, killed', watchdog.output()), watchdog.output()
    # Silent from its last heartbeat, up to a period before the SIGSTOP; checked twice a period.
    assert hang - HEARTBEAT_PERIOD <= restarted_after < hang + 5.0
    assert run.supervisor.restarts == [('simulator', -signal.SIGKILL)], run.lines
