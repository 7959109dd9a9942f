"""The supervisor's restart policy on real (tiny, ROS-free) processes: backoff, the cap per
time window, what is never restarted, the error that names the node and its log, and the
hung node (its heartbeats given here as times: the ROS side is test_watchdog.py's)."""
from __future__ import annotations

import re
import sys
import time

import pytest

from lg_ros.pipeline.cut_off import CutOffWatch
from lg_ros.pipeline.options import RestartPolicy
from lg_ros.pipeline.supervisor import NodeDied, NodeFailed, Supervisor


def exits(code: int, line: str = 'working') -> list[str]:
    return [sys.executable, '-c', f'import sys; print({line!r}, flush=True); sys.exit({code})']


SLEEPS = [sys.executable, '-c', 'import time; time.sleep(60)']   # alive, and never heard


def poll_until(supervisor: Supervisor, done, timeout: float = 30.0) -> None:
    deadline = time.monotonic() + timeout
    while not done():
        assert time.monotonic() < deadline, 'timed out'
        supervisor.poll()
        time.sleep(0.01)


def test_a_dead_node_is_restarted_with_a_doubling_backoff_then_given_up(tmp_path) -> None:
    lines: list[str] = []
    policy = RestartPolicy(max_restarts=2, window=60.0, backoff=0.2, backoff_max=8.0)
    supervisor = Supervisor({}, tmp_path, policy, log=lines.append)
    started = time.monotonic()
    supervisor.start('worker', exits(1, 'last words'))
    with pytest.raises(NodeFailed) as failed:
        poll_until(supervisor, lambda: False)
    assert supervisor.starts('worker') == 3 and time.monotonic() - started >= 0.2 + 0.4
    assert [line.split(';')[1].split(' (log')[0].strip() for line in lines if 'exited' in line] == [
        'restart 1 of at most 2 in 60 s, in 0.2 s', 'restart 2 of at most 2 in 60 s, in 0.4 s']
    message = str(failed.value)
    assert message.startswith('worker exited with code 1; restarted 2 times in the last 60 s, '
                              'giving up. Last lines of ') and message.endswith('last words')
    log = (tmp_path / 'worker.log').read_text()
    assert log.count('last words') == 3 and '--- lg pipeline: restart 2 of worker ---' in log


def test_deaths_outside_the_window_do_not_count(tmp_path) -> None:
    policy = RestartPolicy(max_restarts=1, window=0.3, backoff=0.4, backoff_max=0.4)
    supervisor = Supervisor({}, tmp_path, policy, log=lambda _: None)
    supervisor.start('worker', exits(1))
    poll_until(supervisor, lambda: supervisor.starts('worker') >= 4)   # never more than 1 in 0.3 s
    supervisor.stop(['worker'], 5.0)


def test_a_bad_setting_exit_and_an_unrestartable_node_end_the_run_at_once(tmp_path) -> None:
    supervisor = Supervisor({}, tmp_path, RestartPolicy(), log=lambda _: None)
    supervisor.start('simulator', exits(2, 'simulator: error: bad gear file'))
    with pytest.raises(NodeFailed, match=r'(?s)code 2; a restart would fail the same way.*bad gear'):
        poll_until(supervisor, lambda: False)
    supervisor = Supervisor({}, tmp_path, RestartPolicy(), log=lambda _: None)
    supervisor.start('recorder', exits(1), restartable=False)
    with pytest.raises(NodeDied) as died:
        poll_until(supervisor, lambda: False)
    assert died.value.name == 'recorder' and not isinstance(died.value, NodeFailed)
    assert supervisor.starts('recorder') == 1


def test_a_restart_waits_for_its_backoff_and_stop_cancels_it(tmp_path) -> None:
    supervisor = Supervisor({}, tmp_path, RestartPolicy(backoff=0.5), log=lambda _: None)
    supervisor.start('simulator', exits(1))
    poll_until(supervisor, lambda: supervisor.nodes['simulator'].restart_at is not None)
    supervisor.poll()
    assert supervisor.starts('simulator') == 1          # still in its backoff
    poll_until(supervisor, lambda: supervisor.starts('simulator') == 2)
    poll_until(supervisor, lambda: supervisor.nodes['simulator'].restart_at is not None)
    supervisor.stop(['simulator'], 5.0)
    time.sleep(1.2)                                     # past the second backoff (1 s)
    supervisor.poll()
    assert supervisor.starts('simulator') == 2          # stopped: not restarted again


def test_a_hung_node_is_killed_and_restarted_by_the_same_policy(tmp_path) -> None:
    """Silent for hang_timeout after its last heartbeat (`heard`), or never heard within
    startup_timeout of its start: killed, then the crash policy (backoff, cap, message)."""
    lines: list[str] = []
    heard: dict[str, float] = {}
    supervisor = Supervisor({}, tmp_path, RestartPolicy(max_restarts=1, backoff=0.1),
                            log=lines.append, heard=heard.get, hang_timeout=1.0,
                            startup_timeout=1.5)
    supervisor.start('worker', SLEEPS)
    first = supervisor.process('worker')
    heard['worker'] = time.monotonic()                  # one heartbeat, then silence
    poll_until(supervisor, lambda: supervisor.starts('worker') == 2)
    assert first.returncode == -9
    assert lines[0].startswith(f'lg pipeline: worker (pid {first.pid}) hung: no heartbeat for '
                               '1 s, killed; restart 1 of at most 1 in 300 s, in 0.1 s'), lines
    started = time.monotonic()                          # the new one is never heard
    with pytest.raises(NodeFailed, match=r'^worker hung: no heartbeat for 2 s, killed; restarted '
                                         r'1 times in the last 300 s, giving up'):
        poll_until(supervisor, lambda: False)
    assert time.monotonic() - started > 1.4             # startup_timeout, not hang_timeout


def test_a_hung_recorder_ends_the_run_as_a_dead_one(tmp_path) -> None:
    supervisor = Supervisor({}, tmp_path, RestartPolicy(), log=lambda _: None,
                            heard=lambda name: None, hang_timeout=1.0, startup_timeout=1.0)
    supervisor.start('recorder', SLEEPS,
                     restartable=False)
    with pytest.raises(NodeDied) as died:
        poll_until(supervisor, lambda: False)
    assert died.value.code == -9 and died.value.hung >= 1.0
    assert str(died.value) == f'recorder hung: no heartbeat for {died.value.hung:.0f} s, killed'


def _cut_off_run(tmp_path, status: str, simulator_first: bool = True, backoff: float = 0.1,
                 goal_sent=lambda: None):
    """An 'optimiser' and a 'simulator' (alive, silent processes whose heartbeats are the
    times given here), the optimiser's status `status`, the supervisor's cut-off watch
    after 0.5 s of waiting (lg pipeline's: `cut_off_after(hang_timeout)`), the pipeline's
    goal sent at `goal_sent()`."""
    lines: list[str] = []
    heard: dict[str, float] = {}
    supervisor = Supervisor({}, tmp_path, RestartPolicy(max_restarts=1, backoff=backoff),
                            log=lines.append, heard=heard.get, hang_timeout=1.0)
    supervisor.cut_off = CutOffWatch(['simulator'], 0.5,
                                     status=lambda name: status, launched=supervisor.launched,
                                     alive=supervisor.alive, goal_sent=goal_sent)
    for name in ('simulator', 'optimiser') if simulator_first else ('optimiser', 'simulator'):
        supervisor.start(name, SLEEPS)
        time.sleep(0.05)                      # the second one is the newer process

    def poll_beating(done, timeout: float = 10.0) -> None:
        deadline = time.monotonic() + timeout
        while not done() and time.monotonic() < deadline:
            heard.update(simulator=time.monotonic(), optimiser=time.monotonic())
            supervisor.poll()
            time.sleep(0.01)
    return supervisor, lines, poll_beating


def test_an_optimiser_waiting_beside_older_live_simulators_is_cut_off_and_restarted(
        tmp_path) -> None:
    """The optimiser, newer than its simulator, says 'waiting for simulators' while the
    simulator heartbeats (what Fast DDS's shared-memory transport can leave a process
    restarted after a SIGKILL in, lg_ros.pipeline.cut_off): killed and restarted after
    `after` s, by the crash policy; the simulator is left alone."""
    supervisor, lines, poll_beating = _cut_off_run(tmp_path, 'waiting for simulators')
    first, simulator = supervisor.process('optimiser'), supervisor.process('simulator')
    started = time.monotonic()
    poll_beating(lambda: supervisor.starts('optimiser') == 2)
    assert supervisor.starts('optimiser') == 2 and time.monotonic() - started >= 0.5
    assert first.returncode == -9 and supervisor.process('simulator') is simulator
    assert re.match(rf'lg pipeline: optimiser \(pid {first.pid}\) cut off: waiting for '
                    r'simulators for \d s while simulator heartbeats, killed; restart 1 of at '
                    r'most 1 in 300 s', lines[0]), lines
    with pytest.raises(NodeFailed, match=r'^optimiser cut off: waiting for simulators for '
                                         r'\d s while simulator heartbeats, killed; '
                                         r'restarted 1 times'):
        poll_beating(lambda: False)
    supervisor.stop(['simulator'], 5.0)


def test_a_simulator_newer_than_the_waiting_optimiser_is_cut_off_once_it_had_its_time(
        tmp_path) -> None:
    """The simulator started after the optimiser: of the two, it is the suspect. It gets
    `after` s of its own life to be reached, then it is restarted; the optimiser is left
    alone."""
    supervisor, lines, poll_beating = _cut_off_run(tmp_path, 'waiting for simulators',
                                                   simulator_first=False)
    first, optimiser = supervisor.process('simulator'), supervisor.process('optimiser')
    poll_beating(lambda: supervisor.starts('simulator') == 2)
    assert supervisor.starts('simulator') == 2 and first.returncode == -9
    assert time.monotonic() - supervisor.launched('optimiser') >= 0.5 + 0.05
    assert supervisor.process('optimiser') is optimiser and optimiser.returncode is None
    assert re.match(rf'lg pipeline: simulator \(pid {first.pid}\) cut off: unreached by the '
                    r'optimiser \(waiting for simulators\) for \d s while it heartbeats, '
                    r'killed; restart 1 of at most 1', lines[0]), lines
    supervisor.stop(['optimiser', 'simulator'], 5.0)


def test_a_dead_optimisers_wait_cuts_nobody_off(tmp_path) -> None:
    """The optimiser dies while it waits: until its restart says otherwise, nobody is
    waiting, so the newer simulator is not blamed."""
    supervisor, lines, poll_beating = _cut_off_run(tmp_path, 'waiting for simulators',
                                                   simulator_first=False, backoff=5.0)
    poll_beating(lambda: False, timeout=0.3)
    supervisor.process('optimiser').kill()
    poll_beating(lambda: False, timeout=1.0)         # past the simulator's `after`
    assert supervisor.starts('simulator') == 1, lines
    assert len(lines) == 1 and 'optimiser' in lines[0] and 'exited' in lines[0], lines
    supervisor.stop(['optimiser', 'simulator'], 5.0)


@pytest.mark.parametrize('simulator_first', [True, False])
def test_an_optimiser_that_runs_cuts_nobody_off(tmp_path, simulator_first: bool) -> None:
    supervisor, lines, poll_beating = _cut_off_run(tmp_path, 'running', simulator_first)
    poll_beating(lambda: False, timeout=1.5)
    assert supervisor.starts('optimiser') == supervisor.starts('simulator') == 1, lines
    supervisor.stop(['optimiser', 'simulator'], 5.0)


def test_an_optimiser_idle_after_the_goal_was_sent_is_cut_off_and_restarted(tmp_path) -> None:
    """The goal went out but the optimiser's heartbeat still says 'idle': the goal never
    reached it (a restarted one's lost port, lg_ros.pipeline.cut_off). Killed and restarted
    after `after` s, by the crash policy; the simulator is left alone."""
    sent = time.monotonic()
    supervisor, lines, poll_beating = _cut_off_run(tmp_path, 'idle', goal_sent=lambda: sent)
    first, simulator = supervisor.process('optimiser'), supervisor.process('simulator')
    poll_beating(lambda: supervisor.starts('optimiser') == 2)
    assert supervisor.starts('optimiser') == 2 and time.monotonic() - sent >= 0.5
    assert first.returncode == -9 and supervisor.process('simulator') is simulator
    assert re.match(rf'lg pipeline: optimiser \(pid {first.pid}\) cut off: idle for \d s '
                    r'after the goal was sent, killed; restart 1 of at most 1', lines[0]), lines
    supervisor.stop(['optimiser', 'simulator'], 5.0)


def test_an_idle_optimiser_is_left_alone_until_the_goal_was_sent_and_its_time_passed(
        tmp_path) -> None:
    sent: list[float] = []
    supervisor, lines, poll_beating = _cut_off_run(
        tmp_path, 'idle', goal_sent=lambda: sent[0] if sent else None)
    poll_beating(lambda: False, timeout=1.0)       # idle past `after`, no goal sent yet
    sent.append(time.monotonic())
    poll_beating(lambda: False, timeout=0.3)       # sent, but not `after` s ago
    assert supervisor.starts('optimiser') == supervisor.starts('simulator') == 1, lines
    supervisor.stop(['optimiser', 'simulator'], 5.0)


def test_an_optimiser_waiting_for_silent_simulators_is_not_cut_off(tmp_path) -> None:
    supervisor, lines, _ = _cut_off_run(tmp_path, 'waiting for simulators')
    heard = supervisor.heard
    deadline = time.monotonic() + 1.5
    while time.monotonic() < deadline:      # only the optimiser heartbeats
        supervisor.heard = lambda name: time.monotonic() if name == 'optimiser' else heard(name)
        supervisor.poll()
        time.sleep(0.01)
    assert supervisor.starts('optimiser') == supervisor.starts('simulator') == 1, lines
    supervisor.stop(['optimiser', 'simulator'], 5.0)
