"""`lg pipeline` survives the crash of its nodes: the real command as a child process, its
nodes found as its children and SIGKILLed by pid mid-run.

The run is a tiny SCM problem (4^4 cells, no refinement, batches of 64 cells: about 440
drops in several batches, each checkpointed), evaluated in requests of 8 designs. Kills
trigger on the optimiser's first checkpoint (a file the run writes), when the later
batches are in flight. The undisturbed answer is computed in this process, once.
"""
from __future__ import annotations

import os
import re
import signal
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml

from support import REPO, child_pythonpath, scm_reference
from support.ros_helpers import wait_for

SCM = 'divisions: 4\nlevels: 0\nfd_scheme: forward\nbatch_size: 64\nknee_k: 2\n'
# 8^4 cells, 64 batches: a Ctrl-C sent at the first checkpoint lands seconds before the run
# could end, where the rest of SCM's 4 batches can pass before the pipeline handles it.
SCM_LONG = SCM.replace('divisions: 4', 'divisions: 8')
RUN = 'killed'
pytestmark = pytest.mark.timeout(300)


class Pipeline:
    """One `lg pipeline` process, its node processes (its children) and its files."""

    def __init__(self, tmp: Path, run_name: str = RUN, *args: str, scm_yaml: str = SCM,
                 **settings) -> None:
        self.tmp, self.run_name = tmp, run_name
        self.bags = tmp / 'bags'
        scm, optimiser, config = tmp / 'scm.yaml', tmp / 'optimiser.yaml', tmp / 'pipeline.yaml'
        scm.write_text(scm_yaml)
        params = yaml.safe_load((REPO / 'config' / 'optimiser.yaml').read_text())
        params['/**']['ros__parameters'].update(request_size=8, publish_drops=False)
        optimiser.write_text(yaml.safe_dump(params))
        settings_file = yaml.safe_load((REPO / 'config' / 'pipeline.yaml').read_text())
        settings_file['params_files'] = {'optimiser': str(optimiser)}
        config.write_text(yaml.safe_dump({**settings_file, **settings}))
        from lg_ros.pipeline.processes import executable
        env = dict(os.environ, PYTHONPATH=child_pythonpath(), PYTHONUNBUFFERED='1')
        self.log_path = tmp / f'lg_pipeline.{run_name}.log'
        self._log = self.log_path.open('wb')
        self.proc = subprocess.Popen(
            [str(executable('lg')), 'pipeline', '--config', str(config), '--scm', str(scm),
             '--run-name', run_name, '--bags-dir', str(self.bags), '--no-progress', *args],
            env=env, cwd=tmp, stdout=self._log, stderr=subprocess.STDOUT)

    @property
    def bag(self) -> Path:
        return self.bags / self.run_name

    @property
    def checkpoint(self) -> Path:
        return self.bags / f'{self.run_name}.state' / 'scm_checkpoint.bin'

    def node_log(self, node: str) -> str:
        return (self.bags / '.logs' / self.run_name / f'{node}.log').read_text(errors='replace')

    def output(self) -> str:
        if not self._log.closed:
            self._log.flush()
        return self.log_path.read_text(errors='replace')

    def nodes(self) -> dict[str, int]:
        """The node processes that are children of lg pipeline now: name -> pid."""
        found: dict[str, int] = {}
        tasks = Path(f'/proc/{self.proc.pid}/task')
        for task in (tasks.iterdir() if tasks.is_dir() else ()):
            try:
                pids = (task / 'children').read_text().split()
            except OSError:
                continue
            for pid in map(int, pids):
                try:
                    argv = Path(f'/proc/{pid}/cmdline').read_bytes().split(b'\0')
                except OSError:
                    continue
                words = [a.decode() for a in argv]
                exe = next((Path(w).name for w in words if w.endswith('_node')), None)
                if exe is None:
                    continue
                name = exe[:-len('_node')]
                renamed = [w.split(':=')[1] for w in words if w.startswith('__node:=')]
                found[renamed[0] if renamed else name] = pid
        return found

    def kill_at_first_checkpoint(self, node: str) -> int:
        """SIGKILL `node` by pid once the first batch is checkpointed; its pid."""
        wait_for(lambda: self.checkpoint.exists() or self.proc.poll() is not None, 240,
                 'the first checkpoint\n' + self.output(), poll=0.01)
        assert self.proc.poll() is None, self.output()
        self.started = self.nodes()
        pid = self.started[node]
        os.kill(pid, signal.SIGKILL)
        return pid

    def assert_no_node_left(self) -> None:
        """Every node process seen at the kill has exited (lg pipeline reaped them)."""
        for name, pid in self.started.items():
            try:
                os.kill(pid, 0)
            except ProcessLookupError:
                continue
            raise AssertionError(f'{name} (pid {pid}) outlived lg pipeline')

    def wait(self, timeout: float = 240.0) -> int:
        try:
            return self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            logs = '\n'.join(f'--- {path.name} ---\n{path.read_text(errors="replace")[-3000:]}'
                             for path in sorted(self.bags.glob(f'.logs/{self.run_name}/*.log')))
            raise AssertionError(f'lg pipeline still running after {timeout:g} s\n'
                                 f'{self.output()[-3000:]}\n{logs}') from None
        finally:
            self._log.close()

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(60)
            except subprocess.TimeoutExpired:
                self.proc.kill()
        self._log.close()


@pytest.fixture
def pipeline(tmp_path):
    started: list[Pipeline] = []

    def start(*args, run_name: str = RUN, scm_yaml: str = SCM, **settings) -> Pipeline:
        started.append(Pipeline(tmp_path, run_name, *args, scm_yaml=scm_yaml, **settings))
        return started[-1]

    yield start
    for p in started:
        p.close()


def read_bag(bag: Path) -> tuple[np.ndarray | None, list[tuple[int, tuple]], int]:
    """The last Pareto set (sorted rows), the (drop id, design) of every DropResult, and the
    message count, read with rosbags; the same count must come out of `mcap` +
    `mcap-ros2-support` decoding."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader
    pareto, ids, count = None, [], 0
    with AnyReader([bag]) as reader:
        for conn, _, raw in reader.messages():
            count += 1
            if conn.topic == '/landing_gear/scm/pareto':
                pareto = reader.deserialize(raw, conn.msgtype).designs
            elif conn.topic == '/landing_gear/drop_result':
                msg = reader.deserialize(raw, conn.msgtype)
                ids.append((int(msg.drop_id), tuple(msg.design)))
    decoded = 0
    for path in bag.glob('*.mcap'):
        with path.open('rb') as f:
            for _ in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
                decoded += 1
    assert decoded == count > 0, (decoded, count)
    return (None if pareto is None else scm_reference.sorted_rows(pareto)), ids, count


def assert_finished_like_undisturbed(p: Pipeline, code: int) -> None:
    expected, total = scm_reference.undisturbed_pareto(SCM)
    assert code == 0, p.output()[-4000:]
    pareto, ids, _ = read_bag(p.bag)
    assert pareto is not None and pareto.tolist() == expected.tolist()
    assert re.search(rf'^{total} evaluations, \d+ cache hits(, \d+ node restarts)?, pipeline '
                     r'wall time', p.output(), re.M), p.output()[-3000:]
    # A simulator killed after publishing a request's results but before answering it has
    # them published again by the re-send, under the same ids: a repeat, never one id for
    # two designs.
    designs_of: dict[int, set] = {}
    for drop_id, design in ids:
        designs_of.setdefault(drop_id, set()).add(design)
    assert all(len(d) == 1 for d in designs_of.values()), 'a drop id was given to two designs'
    assert len(designs_of) >= total, (len(designs_of), total)   # every evaluation recorded


def restart_lines(p: Pipeline, node: str) -> list[str]:
    return re.findall(rf'lg pipeline: {node} \(pid \d+\) exited with code -9; restart \d+ .*',
                      p.output())


def test_one_of_two_simulators_killed(pipeline) -> None:
    p = pipeline('--simulators', '2')
    victim = p.kill_at_first_checkpoint('simulator_0')
    code = p.wait()
    assert_finished_like_undisturbed(p, code)
    p.assert_no_node_left()
    # Logged at once, then restarted after its backoff (0.5 s).
    assert restart_lines(p, 'simulator_0') and f'pid {victim}' in restart_lines(p, 'simulator_0')[0]


def test_the_only_simulator_killed(pipeline) -> None:
    p = pipeline()
    p.kill_at_first_checkpoint('simulator')
    code = p.wait()
    assert_finished_like_undisturbed(p, code)
    assert restart_lines(p, 'simulator') and 'lg pipeline: restarting simulator' in p.output()
    assert re.search(r'simulator/evaluate: (service gone|server restarted|no answer in [\d.]+ s) '
                     r'with \d+ designs; re-sending them', p.node_log('optimiser')), \
        p.node_log('optimiser')[-3000:]


def test_the_optimiser_killed_resumes_on_the_same_run(pipeline) -> None:
    _, total = scm_reference.undisturbed_pareto(SCM)
    p = pipeline()
    p.kill_at_first_checkpoint('optimiser')
    code = p.wait()
    assert_finished_like_undisturbed(p, code)
    assert restart_lines(p, 'optimiser'), p.output()
    log = p.node_log('optimiser')
    match = re.search(r'resumed (\d+) designs from .*; evaluated (\d+) here, (\d+) of them '
                      r'again \(in flight', log)
    assert match, log[-3000:]
    resumed, here, again = map(int, match.groups())
    # From disk what was checkpointed (the first k batches of the undisturbed run);
    # simulated again only batch k+1, the one in flight.
    sizes = scm_reference.undisturbed_batches(SCM)
    done = list(np.cumsum(sizes))
    assert resumed in done and resumed + here == total, (resumed, here, sizes)
    assert again == sizes[done.index(resumed) + 1], (again, sizes)


def test_the_recorder_killed_stops_the_run_resumable(pipeline) -> None:
    p = pipeline()
    p.kill_at_first_checkpoint('recorder')
    code = p.wait()
    out = p.output()
    assert code == 2, out[-3000:]
    assert 'the recorder exited with code -9, so the run stopped' in out, out[-3000:]
    assert f'--resume-from {RUN}' in out and 'repaired and indexed' in out, out[-3000:]
    assert (p.bag / 'metadata.yaml').is_file()
    read_bag(p.bag)                                # repaired: reads with rosbags and mcap
    assert p.checkpoint.is_file()
    p.assert_no_node_left()


def test_ctrl_c_stops_cleanly_with_an_indexed_bag_and_the_state_kept(pipeline) -> None:
    """(The success path of --resume-from is tests/ros/test_pipeline_resume.py.)"""
    p = pipeline(scm_yaml=SCM_LONG)
    wait_for(lambda: p.checkpoint.exists() or p.proc.poll() is not None, 240,
             'the first checkpoint\n' + p.output(), poll=0.01)
    assert p.proc.poll() is None, p.output()
    p.started = p.nodes()
    p.proc.send_signal(signal.SIGINT)
    code = p.wait()
    assert code == 130, p.output()[-3000:]
    assert 'closed and indexed; the optimiser state is kept in' in p.output(), p.output()[-3000:]
    assert f'--resume-from {RUN}' in p.output()
    assert (p.bag / 'metadata.yaml').is_file() and p.checkpoint.is_file()
    assert re.search(rf'optimisation stopped \(cancelled [^)]*\); {re.escape(str(p.checkpoint))} '
                     'keeps what was evaluated', p.node_log('optimiser')), \
        p.node_log('optimiser')[-3000:]
    read_bag(p.bag)                                # indexed as closed: no repair needed
    p.assert_no_node_left()


def test_restarts_exhausted_name_the_node_and_its_log(pipeline) -> None:
    p = pipeline(restart={'max_restarts': 0})
    victim = p.kill_at_first_checkpoint('simulator')
    code = p.wait()
    out = p.output()
    assert code == 2, out[-3000:]
    assert re.search(r'lg pipeline: error: simulator exited with code -9; restarted 0 times in '
                     r'the last 300 s, giving up\. Last lines of \S+simulator\.log:', out), out[-3000:]
    tail = out.split('simulator.log:', 1)[1]
    assert p.node_log('simulator').strip().splitlines()[-1] in tail
    assert f'--resume-from {RUN}' in out and p.checkpoint.is_file()
    assert (p.bag / 'metadata.yaml').is_file()     # the recorder closed the bag
    read_bag(p.bag)
    p.assert_no_node_left()
    assert victim not in p.nodes().values()
