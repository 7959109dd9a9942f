"""One `lg pipeline` run: start the nodes, supervise them, send the goal, stop in order.

The nodes run as the installed lib/lg_ros executables (what `ros2 run` starts), each in
its own session on a private ROS_DOMAIN_ID with discovery limited to this host, so a
Ctrl-C reaches only this process, which then stops them in order: optimiser, simulators
(they wait until the recorder has acknowledged every sample), recorder (it drains, then
closes an indexed bag). What happens when a node dies, or hangs (its heartbeat on
/diagnostics silent for `hang_timeout`: it is killed; so is an optimiser or a simulator
that heartbeats but is cut off from the other, `cut_off`), is the supervisor's policy:

- a simulator: restarted under its name; the optimiser re-sends its lost requests;
- the optimiser: restarted on the same run; it resumes from bags/<run>.state/ and the
  goal is sent to it again;
- the recorder: the run stops (a second recorder would start a second bag); the bag is
  repaired and the optimiser state kept, and the error says how to --resume-from.
A node that is stopped or hung when the run ends is killed, not waited for.
"""
from __future__ import annotations

import signal
import sys
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from lg_ros import runs
from lg_ros.errors import LgError
from lg_ros.pipeline.cut_off import CutOffWatch, cut_off_after
from lg_ros.pipeline.goal_client import NAMESPACE, GoalClient, wait_until
from lg_ros.pipeline.options import PipelineOptions
from lg_ros.pipeline.supervisor import USAGE_ERROR, NodeDied, NodeFailed, Supervisor

RECORDED_TOPICS = ('gear_state', 'tire_force', 'strut_stress', 'drop_result', 'scm/progress',
                   'scm/pareto', 'run_config')


@dataclass
class PipelineRun:
    """What a finished run leaves: its bag, the Optimise result and the node logs."""

    run_name: str
    bag_dir: Path
    result: Any                   # lg_interfaces Optimise.Result
    domain_id: int
    log_dir: Path
    exit_codes: dict[str, int]
    wall_time: float
    restarts: list[tuple[str, int | None]]   # (node, exit code) of every restart
    heartbeat_gaps: dict[str, float]          # node -> longest wait between two heartbeats [s]


def resume_hint(bags_dir: Path, run_name: str) -> str:
    return (f'the optimiser state is kept in {runs.state_dir(bags_dir, run_name)}; continue '
            f'with: lg pipeline --resume-from {run_name} --run-name <new name>')


def run_pipeline(options: PipelineOptions, log=None) -> PipelineRun:
    """Run the pipeline to its Pareto set; LgError when it cannot finish (a node that keeps
    dying, the recorder lost, a failed optimisation), with the state left resumable."""
    from lg_ros.nodes.diagnostics import FINAL_REPORT_TIMEOUT
    from lg_ros.pipeline.processes import private_domain_id, release_domain_id, ros_env

    log = log or (lambda line: print(line, file=sys.stderr, flush=True))
    started = time.monotonic()
    run_name = options.run_name or runs.default_run_name()
    bags_dir = Path(options.bags_dir)
    bag_dir, optimiser_state = _run_directories(options, bags_dir, run_name)
    log_dir = runs.log_dir(bags_dir, run_name)
    domain_id = private_domain_id()
    n = options.simulators
    sim_names = ['simulator'] if n == 1 else [f'simulator_{i}' for i in range(n)]
    supervisor = Supervisor(ros_env(domain_id), log_dir, options.restart, log=log,
                            hang_timeout=options.hang_timeout,
                            startup_timeout=options.startup_timeout,
                            stop_grace=FINAL_REPORT_TIMEOUT)
    hint = resume_hint(bags_dir, options.resume_from or run_name)

    client = None
    goal = None
    codes: dict[str, int] = {}
    gaps: dict[str, float] = {}
    with _interrupt_on_sigterm():
        try:
            client = GoalClient(domain_id)
            supervisor.heard = client.heard
            if options.hang_timeout > 0:
                supervisor.cut_off = CutOffWatch(
                    sim_names, cut_off_after(options.hang_timeout),
                    status=lambda name: client.reported(name).get('status'),
                    launched=supervisor.launched, alive=supervisor.alive,
                    goal_sent=lambda: client.goal_sent_at)
            _start_nodes(supervisor, client, options, run_name, bags_dir, optimiser_state,
                         sim_names)
            goal = _optimise(client, supervisor, options)
        except NodeDied as exc:
            codes = _stop(supervisor, sim_names, options.stop_timeout, log,
                          recorder_lost=exc.name == 'recorder')
            raise LgError(_lost_node_message(exc, _bag_state(codes, bag_dir)[1], hint)) from None
        except KeyboardInterrupt:
            codes = _stop(supervisor, sim_names, options.stop_timeout, log)
            log(f'lg pipeline: interrupted; nodes stopped; {_bag_state(codes, bag_dir)[1]}; '
                f'{hint}')
            raise
        except BaseException:
            codes = _stop(supervisor, sim_names, options.stop_timeout, log)
            raise
        else:
            codes = _stop(supervisor, sim_names, options.stop_timeout, log)
        finally:
            if client is not None:
                gaps = {name.rsplit('/', 1)[-1]: gap
                        for name, gap in client.heartbeats.largest_gaps().items()}
                client.close()
            release_domain_id(domain_id)
    if not goal.success:
        raise LgError(f'optimisation failed: {goal.message} (node logs in {log_dir}); {hint}')
    readable, bag = _bag_state(codes, bag_dir)
    if codes.get('recorder') != 0 or not readable:
        # e.g. killed while it drained: what it had flushed is kept, and indexed now
        what = (f'the recorder did not close the bag cleanly (exit {codes.get("recorder")};'
                f' log {log_dir / "recorder.log"}); {bag}')
        if not readable:
            raise LgError(what)
        log(f'lg pipeline: warning: {what}')
    return PipelineRun(run_name, bag_dir, goal, domain_id, log_dir, codes,
                       time.monotonic() - started, list(supervisor.restarts), gaps)


def _run_directories(options: PipelineOptions, bags_dir: Path, run_name: str
                     ) -> tuple[Path, Path]:
    """The run's bag directory and the optimiser state it starts from; LgError for a run
    name that is taken or an optimiser state that is missing or left over."""
    bag_dir = runs.bag_dir(bags_dir, run_name)
    if bag_dir.exists():
        raise LgError(f'{bag_dir} exists already; choose another --run-name (with '
                      f'--resume-from {run_name} to continue its optimisation)')
    # The optimiser's checkpoint and drop ids live beside the bag, which is never reused.
    optimiser_state = runs.state_dir(bags_dir, options.resume_from or run_name)
    if options.resume_from and not optimiser_state.is_dir():
        raise LgError(f'--resume-from {options.resume_from}: no optimiser state {optimiser_state}')
    if not options.resume_from and optimiser_state.is_dir() and any(optimiser_state.iterdir()):
        # A new run would resume from it silently, and its bag lack the earlier evaluations.
        raise LgError(f'{optimiser_state} holds the optimiser state of an earlier run '
                      f'{run_name!r}; continue it with --resume-from {run_name} and a new '
                      f'--run-name, or remove that directory to start afresh')
    return bag_dir, optimiser_state


def _start_nodes(supervisor: Supervisor, client: GoalClient, options: PipelineOptions,
                 run_name: str, bags_dir: Path, optimiser_state: Path,
                 sim_names: list[str]) -> None:
    """The recorder, the simulators and the optimiser, until every simulator serves and the
    recorder has subscribed to every recorded topic."""
    from lg_ros.nodes.diagnostics import HEARTBEAT_PERIOD
    from lg_ros.paths import config_path
    from lg_ros.pipeline.processes import executable, ros_args

    files = {node: options.params_files.get(node) or config_path(f'{node}.yaml')
             for node in ('simulator', 'optimiser', 'recorder')}
    gear = options.gear_config or config_path('gear.yaml')
    services = [f'{NAMESPACE}/{name}/evaluate' for name in sim_names]
    supervisor.start('recorder', [str(executable('recorder_node')), *ros_args(
        [files['recorder']], {'run_name': run_name, 'bags_dir': str(bags_dir)})],
        restartable=False)
    for i, name in enumerate(sim_names):
        # A restarted one is told from the dead one, which DDS lists for about 20 s more,
        # by its endpoint GID: the optimiser re-sends at once. The gear goes in as
        # gear_file, read by the gear-file loader the optimiser uses: a file of pairs
        # ([[x, y], ...]) is no ROS params file.
        supervisor.start(name, [str(executable('simulator_node')), *ros_args(
            [files['simulator']],
            {'gear_file': str(gear), 'min_subscribers': 1,
             'diagnostics_period': HEARTBEAT_PERIOD},
            {'__node': name} if name != 'simulator' else {})])
        if i == 0 and len(sim_names) > 1:
            # The first one compiles the model into numba's cache (minutes on a fresh
            # install); the others then load it instead of all compiling.
            client.wait_for_service(services[0], supervisor.poll, options.startup_timeout)
    supervisor.start('optimiser', [str(executable('optimiser_node')), *ros_args(
        [files['optimiser']], {
            'run_name': run_name, 'bags_dir': str(bags_dir), 'gear_config': str(gear),
            'state_dir': str(optimiser_state), 'evaluate_services': services,
            'hang_timeout': options.hang_timeout})])
    for service in services:  # every simulator serves before the first batch
        client.wait_for_service(service, supervisor.poll, options.startup_timeout)
    topics = [f'{NAMESPACE}/{t}' for t in RECORDED_TOPICS] + ['/clock']
    wait_until(lambda: not client.unsubscribed(topics) and client.action_ready(),
               supervisor.poll, options.startup_timeout,
               'pipeline not ready: waiting for the recorder and the optimiser')


def _optimise(client: GoalClient, supervisor: Supervisor, options: PipelineOptions):
    from lg_interfaces.action import Optimise

    from lg_ros.progress_bar import LevelProgressBar
    bar = LevelProgressBar(options.progress)

    def show(feedback_msg) -> None:
        p = feedback_msg.feedback.progress
        bar.show(p.level, p.levels, p.cells_done, p.cells_total,
                 f'{p.evaluations} drops, {p.status}', p.stage or 'map')
    goal = Optimise.Goal(config_path=str(options.scm_config or ''),
                         config_yaml=options.scm_yaml(), cases_path=str(options.cases or ''))
    try:
        return client.optimise(goal, show, supervisor.poll,
                               lambda: supervisor.starts('optimiser'), options.startup_timeout)
    finally:
        bar.close()


def _stop(supervisor: Supervisor, sim_names: list[str], timeout: float, log,
          recorder_lost: bool = False) -> dict[str, int]:
    """Optimiser, then simulators (they flush to the recorder), then the recorder; a Ctrl-C
    meanwhile does not cut this short. A node stopped or hung by now is killed first.
    Without a recorder the others have nobody to wait for (a dead one's readers stay
    matched until DDS drops it, about 20 s): they get 2 s, then SIGTERM, which ends their
    waits for acknowledgements."""
    with _sigint_ignored(log):
        recorder_lost = 'recorder' in supervisor.kill_hopeless() or recorder_lost
        senders = ['optimiser', *sim_names]
        timeouts = {name: 2.0 for name in senders} if recorder_lost else {}
        return supervisor.stop([*senders, 'recorder'], timeout, timeouts)


def _lost_node_message(exc: NodeDied, bag: str, hint: str) -> str:
    if isinstance(exc, NodeFailed):
        return f'{exc}\n{bag}; {hint}'
    if exc.code == USAGE_ERROR:         # refused to start: nothing was recorded
        return f'{exc}. Last lines of {exc.log_path}:\n{exc.tail}'
    return (f'the recorder {exc.what}, so the run stopped; {bag}; {hint}. '
            f'Last lines of {exc.log_path}:\n{exc.tail}')


def _bag_state(codes: dict[str, int], bag_dir: Path) -> tuple[bool, str]:
    """(readable, what it is) of the bag once the recorder has stopped; a bag it did not
    close (it was killed) is repaired first, as `lg bag repair` would."""
    from lg_ros.bagtools import repair_bag
    if not bag_dir.exists():
        return True, 'nothing was recorded'
    if codes.get('recorder') == 0 and (bag_dir / 'metadata.yaml').is_file():
        return True, f'the bag {bag_dir} is closed and indexed'
    try:
        report = repair_bag(bag_dir)
    except (LgError, OSError) as error:
        return False, f'the bag {bag_dir} could not be repaired ({error})'
    return True, f'the bag {bag_dir} is {"repaired" if report.repaired else "intact"} and indexed'


@contextmanager
def _interrupt_on_sigterm():
    """SIGTERM stops the run like Ctrl-C (in the main thread; elsewhere nothing changes)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum, frame):
        raise KeyboardInterrupt
    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextmanager
def _sigint_ignored(log):
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    saved = {s: signal.signal(s, lambda *_: log('lg pipeline: still stopping the nodes'))
             for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for signum, handler in saved.items():
            signal.signal(signum, handler)
