"""Crashes survived: real node processes, started here and SIGKILLed by pid mid-run.

Each run is a small SCM problem (4^4 cells, no refinement: ~440 drops in 2 batches); its
Pareto set must equal the undisturbed answer, computed here in-process by lg_ros.scm on
the same GearProblem, bit for bit.
"""
from __future__ import annotations

import re
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from lg_ros.scm.checkpoint import read as read_checkpoint
from lg_ros.nodes.evaluation.discovery import server_instances
from support import scm_reference
from support.ros_helpers import (NodeProcess, private_domain_id, rclpy_context, ros_env,
                                 start_python_node, wait_for, wait_until_serving)

QUICK_SCM = 'divisions: 4\nlevels: 0\nfd_scheme: forward\n'
OUTAGE_TIMEOUT = 6.0   # [s] service_timeout in the all-simulators-down test
pytestmark = [pytest.mark.timeout(300), pytest.mark.heavy]


def undisturbed_pareto() -> tuple[np.ndarray, int]:
    return scm_reference.undisturbed_pareto(QUICK_SCM)


def in_flight_batch(checkpointed: int, scm_yaml: str = QUICK_SCM) -> int:
    """The size of the undisturbed run's batch that follows `checkpointed` designs."""
    sizes = scm_reference.undisturbed_batches(scm_yaml)
    done = np.cumsum(sizes)
    assert checkpointed in done, (checkpointed, sizes)
    return sizes[int(np.flatnonzero(done == checkpointed)[0]) + 1]


class Run:
    """Simulators and an optimiser on a private domain, watched from this process."""

    def __init__(self, tmp: Path, domain: int) -> None:
        self.tmp, self.domain, self.env = tmp, domain, ros_env(domain)
        (tmp / 'scm.yaml').write_text(QUICK_SCM)
        self.sims: dict[int, NodeProcess] = {}
        self.optimisers: list[NodeProcess] = []
        self.progress: list = []
        self.pareto = None
        self._lock = threading.Lock()

    def simulator(self, i: int, **params) -> NodeProcess:
        args = ['--ros-args', '-r', f'__node:=simulator_{i}'] + [
            a for k, v in params.items() for a in ('-p', f'{k}:={v}')]
        sim = start_python_node('lg_ros.nodes.simulator_node', args, self.env,
                                self.tmp / f'simulator_{i}.{len(self.sims)}.log')
        self.sims[i] = sim
        return sim

    def serving(self, *indices: int, timeout: float = 600.0) -> None:
        """Wait until each simulator answers: fault timings start from a live, warm node."""
        for i in indices:
            wait_until_serving(self.node, f'/landing_gear/simulator_{i}/evaluate', timeout,
                               self.sims[i].output)

    def optimiser(self, services: list[int], **params) -> NodeProcess:
        settings = {'scm_config': str(self.tmp / 'scm.yaml'), 'autostart': 'true',
                    'run_name': 'fault', 'bags_dir': str(self.tmp / 'bags'),
                    'publish_drops': 'false', 'request_size': '8', 'service_timeout': '20.0',
                    'evaluate_services': '[' + ', '.join(
                        f"'/landing_gear/simulator_{i}/evaluate'" for i in services) + ']',
                    **{k: str(v) for k, v in params.items()}}
        args = ['--ros-args'] + [a for k, v in settings.items() for a in ('-p', f'{k}:={v}')]
        proc = start_python_node('lg_ros.nodes.optimiser_node', args, self.env,
                                 self.tmp / f'optimiser.{len(self.optimisers)}.log')
        self.optimisers.append(proc)
        return proc

    @property
    def checkpoint(self) -> Path:
        # The state lives beside the bag, not in it: the recorder never reuses a bag.
        return self.tmp / 'bags' / 'fault.state' / 'scm_checkpoint.bin'

    def wait_first_checkpoint(self, optimiser: NodeProcess) -> None:
        """Until the optimiser has checkpointed its first batch: the second is in flight
        then. (The file is the trigger, not DropResults counted here, which this process
        may take in seconds behind the stream, after the run has ended.)"""
        wait_for(self.checkpoint.exists, 150, 'the first checkpoint\n' + optimiser.output(),
                 poll=0.01)

    def watch(self, node) -> None:
        self.node = node
        from lg_interfaces.msg import ParetoSet, ScmProgress

        from lg_ros.nodes.qos import latched_qos, progress_qos

        def on_progress(msg) -> None:
            with self._lock:
                self.progress.append((time.monotonic(), msg.status, int(msg.evaluations)))

        def on_pareto(msg) -> None:
            self.pareto = msg

        node.create_subscription(ScmProgress, '/landing_gear/scm/progress', on_progress,
                                 progress_qos())
        node.create_subscription(ParetoSet, '/landing_gear/scm/pareto', on_pareto,
                                 latched_qos())

    def evaluations(self) -> int:
        with self._lock:
            return max((e for _, _, e in self.progress), default=0)

    def statuses(self) -> list[str]:
        with self._lock:
            return [s for _, s, _ in self.progress]

    def wait_done(self, timeout: float = 180.0) -> np.ndarray:
        optimiser = self.optimisers[-1]
        wait_for(lambda: self.pareto is not None or 'optimisation failed' in optimiser.output(),
                 timeout, 'the Pareto set\n' + optimiser.output()[-3000:])
        assert self.pareto is not None, optimiser.output()[-3000:]
        return scm_reference.sorted_rows(self.pareto.designs)

    def close(self) -> None:
        for proc in [*self.optimisers, *self.sims.values()]:
            proc.stop(timeout=20)


@pytest.fixture
def run(tmp_path):
    domain = private_domain_id()
    run = Run(tmp_path, domain)
    with rclpy_context(domain) as (context, executor):
        import rclpy
        node = rclpy.create_node('fault_watcher', context=context)
        executor.add_node(node)
        run.watch(node)
        try:
            yield run
        finally:
            run.close()
            node.destroy_node()


def test_simulator_killed_mid_batch_work_moves_to_the_survivor(run) -> None:
    expected, _ = undisturbed_pareto()
    victim, survivor = run.simulator(0), run.simulator(1)
    run.serving(0, 1)
    optimiser = run.optimiser([0, 1])
    # The first batch, then the second in requests of 8: once the first is checkpointed,
    # the second is queued at both simulators.
    run.wait_first_checkpoint(optimiser)
    victim.kill()
    killed_at = run.evaluations()
    assert run.wait_done() .tolist() == expected.tolist()
    log = optimiser.output()
    # Its heartbeat stops too: after hang_timeout (10 s), if DDS has not dropped it by then.
    assert re.search(r'simulator_0/evaluate: (service gone|no answer in [\d.]+ s|no heartbeat '
                     r'for \d+ s) with \d+ designs; re-sending them, and the \d+ requests '
                     r'queued behind them', log), log
    assert killed_at < undisturbed_pareto()[1] and survivor.alive() and not victim.alive()


def test_simulator_killed_and_restarted_at_once_gets_the_lost_queue(run) -> None:
    """Restarted under the same name before DDS declares the old process gone, the service
    never leaves the graph; the new process is told apart by its endpoint GID, and the dead
    process's whole queue is re-sent as soon as it appears, not when the oldest request's
    deadline passes (20 s), nor request by request as each one's own deadline passes."""
    expected, _ = undisturbed_pareto()
    victim = run.simulator(0)
    run.serving(0)
    optimiser = run.optimiser([0])   # service_timeout 20 s; the batch is 32 requests of 8
    run.wait_first_checkpoint(optimiser)
    service = '/landing_gear/simulator_0/evaluate'
    dead = server_instances(run.node, service)
    victim.kill()
    run.simulator(0)
    # The graph lists both processes, the dead one until its lease runs out.
    wait_for(lambda: len(server_instances(run.node, service) | dead) == 2, 60, 'the new server')
    assert run.wait_done(timeout=150).tolist() == expected.tolist()
    log = optimiser.output()
    lost = re.findall(r'simulator_0/evaluate: (.+) with \d+ designs; re-sending them, and the '
                      r'(\d+) requests queued behind them', log)
    # 'service gone' when the graph shows only part of the new server for a moment
    # (a request reader without its reply writer): re-sent at once too.
    assert len(lost) == 1 and lost[0][0] in ('server restarted', 'service gone') \
        and int(lost[0][1]) > 0, log
    assert 'no simulator answered' not in log


def test_simulator_killed_mid_published_drop_and_restarted_gets_the_drop_again(run) -> None:
    """A published drop (RunDrop, publish=true) whose simulator is SIGKILLed while it
    publishes, and restarted at once, is re-sent to the new process under the same drop id
    as soon as it appears, not once its deadline (service_timeout + Tf = 25 s) has passed."""
    from lg_interfaces.msg import GearState
    from rclpy.qos import qos_profile_sensor_data
    (run.tmp / 'scm.yaml').write_text(QUICK_SCM + 'knee_k: 1\n')
    samples: list[int] = []
    run.node.create_subscription(GearState, '/landing_gear/gear_state',
                                 lambda _: samples.append(1), qos_profile_sensor_data)
    victim = run.simulator(0, real_time_factor=2.0)   # a 5 s drop publishes for 2.5 s
    run.serving(0)
    optimiser = run.optimiser([0], publish_drops='true')
    wait_for(lambda: samples, 150, 'a published drop\n' + optimiser.output())
    victim.kill()
    run.simulator(0, real_time_factor=2.0)
    wait_for(lambda: 'done' in run.statuses(), 120, "the run's 'done'\n" + optimiser.output())
    log = optimiser.output()
    lost = re.findall(r'run_drop: drop (\d+) lost: (.+); re-sending it when the simulator '
                      r'answers', log)
    assert len(lost) == 1 and lost[0][1] in ('the server restarted',
                                              'the service left the graph'), log
    assert 'got no answer' not in log and 'failed' not in log, log


def test_optimiser_killed_resumes_from_its_checkpoint(run) -> None:
    expected, total = undisturbed_pareto()
    run.simulator(0)
    run.serving(0)
    first = run.optimiser([0])
    checkpoint = run.checkpoint
    run.wait_first_checkpoint(first)   # killed with the second batch in flight
    first.kill()
    saved_designs = len(read_checkpoint(checkpoint).X)
    assert 0 < saved_designs < total
    run.pareto = None
    resumed_from = len(run.progress)
    second = run.optimiser([0])
    assert run.wait_done().tolist() == expected.tolist()
    match = re.search(r'resumed (\d+) designs from .*; evaluated (\d+) here, (\d+) of them '
                      r'again \(in flight', second.output())
    assert match, second.output()
    resumed, here, again = map(int, match.groups())
    # Only what was in flight at the kill is simulated again: the rest comes from disk. The
    # checkpoint held the first k batches of the undisturbed run; batch k+1 was in flight.
    assert resumed == saved_designs and resumed + here == total and here > 0
    assert again == in_flight_batch(resumed)
    # The resumed run counts like an undisturbed one: evaluations climb to the same total.
    # (Its progress may still be queued behind DropResults in this process: wait for 'done'.)
    wait_for(lambda: 'done' in run.statuses()[resumed_from:], 60, "the resumed run's 'done'")
    after = [e for _, status, e in run.progress[resumed_from:] if status == 'running']
    assert after == sorted(after) and max(after) == total
    assert re.search(rf'Pareto set: \d+ points, \d+ knee; {total} evaluations \({total} drops\), '
                     r'\d+ cache hits',
                     second.output()), second.output()[-2000:]
    assert not (run.tmp / 'bags' / 'fault').exists()   # nothing written where the bag goes


def test_all_simulators_down_the_optimiser_waits_and_carries_on(run) -> None:
    expected, _ = undisturbed_pareto()
    sim = run.simulator(0)
    run.serving(0)
    optimiser = run.optimiser([0], service_timeout=OUTAGE_TIMEOUT, wait_log_period=1.0)
    run.wait_first_checkpoint(optimiser)
    sim.kill()
    killed_at = len(run.statuses())   # progress is latched: earlier statuses are history
    wait_for(lambda: 'waiting for simulators' in run.statuses()[killed_at:], 60,
             "'waiting for simulators' on the progress topic\n" + optimiser.output())
    time.sleep(1.5 * OUTAGE_TIMEOUT)   # down for longer than the service timeout
    assert optimiser.alive() and run.pareto is None
    run.simulator(0)                   # a restarted simulator under the same name
    assert run.wait_done().tolist() == expected.tolist()
    wait_for(lambda: 'done' in run.statuses()[killed_at:], 60, "the run's 'done'")
    statuses = run.statuses()[killed_at:]
    assert statuses.index('waiting for simulators') < len(statuses) - 1 - statuses[::-1].index('running')
    assert 'waiting for simulators' in optimiser.output()
    assert 'no simulator answered' not in optimiser.output()   # no design given up as failed


def test_pipeline_resume_needs_the_state_and_never_reuses_a_bag(tmp_path) -> None:
    from lg_ros.pipeline import PipelineOptions, run_pipeline
    from lg_ros.errors import LgError
    (tmp_path / 'old').mkdir()   # the killed run's bag
    with pytest.raises(LgError, match=r'old exists already.*--resume-from old'):
        run_pipeline(PipelineOptions(run_name='old', bags_dir=tmp_path))
    with pytest.raises(LgError, match=r'--resume-from old: no optimiser state .*old\.state'):
        run_pipeline(PipelineOptions(run_name='new', bags_dir=tmp_path, resume_from='old'))
    # an earlier run's state whose bag is gone: a new run of that name would resume from it
    (tmp_path / 'gone.state').mkdir()
    (tmp_path / 'gone.state' / 'drop_ids').write_text('17\n')
    with pytest.raises(LgError, match=r'gone\.state holds the optimiser state.*--resume-from gone'):
        run_pipeline(PipelineOptions(run_name='gone', bags_dir=tmp_path))
    assert sorted(p.name for p in tmp_path.iterdir()) == ['gone.state', 'old']
    assert (tmp_path / 'gone.state' / 'drop_ids').read_text() == '17\n'

