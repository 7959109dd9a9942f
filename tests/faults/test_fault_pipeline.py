"""`lg pipeline` survives the crash of its nodes: the real command as a child process, its
nodes found as its children and SIGKILLed by pid mid-run (the harness and the tiny SCM run
are `support.lg_pipeline`'s; hung nodes are test_fault_hangs.py's).
"""
from __future__ import annotations

import re
import signal

import pytest

from support import REPO
from support.lg_pipeline import (RUN, SCM, assert_finished_like_undisturbed,
                                 assert_resumed_with_only_the_batch_in_flight_again, read_bag,
                                 restart_lines)

# 8^4 cells, 64 batches: a Ctrl-C sent at the first checkpoint lands seconds before the run
# could end, where the rest of SCM's 4 batches can pass before the pipeline handles it.
SCM_LONG = SCM.replace('divisions: 4', 'divisions: 8')
pytestmark = [pytest.mark.timeout(300), pytest.mark.heavy]


def test_one_of_two_simulators_killed(pipeline) -> None:
    p = pipeline('--simulators', '2')
    victim = p.signal_at_first_checkpoint('simulator_0')
    code = p.wait()
    assert_finished_like_undisturbed(p, code)
    p.assert_no_node_left()
    # Logged at once, then restarted after its backoff (0.5 s).
    assert restart_lines(p, 'simulator_0') and f'pid {victim}' in restart_lines(p, 'simulator_0')[0]


def test_the_only_simulator_killed(pipeline) -> None:
    p = pipeline()
    p.signal_at_first_checkpoint('simulator')
    code = p.wait()
    assert_finished_like_undisturbed(p, code)
    assert restart_lines(p, 'simulator') and 'lg pipeline: restarting simulator' in p.output()
    assert re.search(r'simulator/evaluate: (service gone|server restarted|no answer in [\d.]+ s|'
                     r'no heartbeat for \d+ s) with \d+ designs; re-sending them',
                     p.node_log('optimiser')), \
        p.node_log('optimiser')[-3000:]


def test_the_optimiser_killed_resumes_on_the_same_run(pipeline) -> None:
    p = pipeline()
    p.signal_at_first_checkpoint('optimiser')
    code = p.wait()
    assert_finished_like_undisturbed(p, code)
    assert restart_lines(p, 'optimiser'), p.output()
    assert_resumed_with_only_the_batch_in_flight_again(p)


def test_the_optimiser_killed_in_a_run_over_landing_cases_resumes(pipeline) -> None:
    """The same kill in a run over cs25's three cases: every design drops three times, the
    run resumes from the checkpoint (violations kept with the objectives) and ends with the
    undisturbed Pareto set and drop count."""
    cases = str(REPO / 'config' / 'cases' / 'cs25.yaml')
    p = pipeline('--cases', cases)
    p.signal_at_first_checkpoint('optimiser')
    code = p.wait()
    assert_finished_like_undisturbed(p, code, cases=cases)
    assert restart_lines(p, 'optimiser'), p.output()
    assert_resumed_with_only_the_batch_in_flight_again(p, cases)


def test_the_recorder_killed_stops_the_run_resumable(pipeline) -> None:
    p = pipeline()
    p.signal_at_first_checkpoint('recorder')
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
    p.wait_first_checkpoint()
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
    victim = p.signal_at_first_checkpoint('simulator')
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
