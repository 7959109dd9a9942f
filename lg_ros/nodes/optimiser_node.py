"""optimiser_node: SCM optimisation of the gear design, evaluated by the simulator nodes.

The `Optimise` action (or `autostart`) runs `lg_ros.scm.optimise` on a `GearProblem`
whose batches go to the simulators' `evaluate` services (`evaluation`). Progress
goes out as action feedback and on `scm/progress`; the Pareto set, latched, on
`scm/pareto`. When SCM is done the node has the simulators publish full drops of the
conventional baseline, the improved baseline and every knee design, and latches the run
config (`run_config`, YAML) that names those drops, so a bag alone makes the report.
Its health (status, evaluations/s, designs in flight, last error) goes to /diagnostics.
"""
from __future__ import annotations

import os
import threading
import time
import traceback
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np
import yaml
from lg_interfaces.action import Optimise
from lg_interfaces.msg import ParetoSet, ScmProgress
from lg_interfaces.srv import RunDrop
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from std_msgs.msg import String

from lg_ros.deferred import Deferred
from lg_ros.errors import LgError
from lg_ros.nodes.acked import wait_for_all_acked
from lg_ros.nodes.conversions import pareto_msg
from lg_ros.nodes.diagnostics import ERROR, OK, WARN, Health, NodeDiagnostics, Rate
from lg_ros.nodes.evaluation import EvaluationCancelled, ServiceEvaluator
from lg_ros.nodes.evaluation.drops import DropPublisher, drop_deadline
from lg_ros.nodes.evaluation.waiting import IDLE
from lg_ros.nodes.heartbeats import Heartbeats
from lg_ros.nodes.parameters import (Param, check, declare, finite_non_negative,
                                     finite_positive, on_set)
from lg_ros.nodes.qos import latched_qos, progress_qos
from lg_ros.nodes.runner import run_node
from lg_ros.plural import counted
from lg_ros.runs import default_run_name, state_dir

CONVENTIONAL = ('two_mass', 'linear')   # MODEL.md §3: the conventional model
IMPROVED = ('flexible', 'hybrid')       # ... and the paper's improved model


class DropIds:
    """Drop ids unique in a run, across simulators and restarts: the next one is on disk
    (written before ids are handed out) whenever a state file is given."""

    def __init__(self, state_file: Path | None) -> None:
        self.path = state_file
        self.next = 0
        if state_file is not None and state_file.is_file():
            self.next = int(state_file.read_text().split()[0])
        self._lock = threading.Lock()

    def take(self, count: int) -> list[int]:
        with self._lock:
            first, self.next = self.next, self.next + int(count)
            if self.path is not None:
                self.path.parent.mkdir(parents=True, exist_ok=True)
                tmp = self.path.with_suffix('.tmp')
                tmp.write_text(f'{self.next}\n')
                tmp.replace(self.path)
        return list(range(first, first + int(count)))


PARAMS = [
    Param('scm_config', '', "SCM config YAML; '' = the SCM defaults (the paper's); applies "
          'to the next optimisation'),
    Param('gear_config', '', "gear params file; '' = scm_config's, else the packaged one; "
          'applies to the next optimisation'),
    Param('run_name', '', 'names the bag and the state directory', read_only=True),
    Param('bags_dir', 'bags', 'parent directory of the run bags and states', read_only=True),
    Param('state_dir', '', "'' = <bags_dir>/<run_name>.state: checkpoint, drop_ids",
          read_only=True),
    Param('checkpoint', '', "'' = <state_dir>/scm_checkpoint.bin; 'none' = off", read_only=True),
    Param('autostart', False, 'optimise at start-up without an action goal', read_only=True),
    Param('evaluate_services', ['/landing_gear/simulator/evaluate'],
          "the simulators' EvaluateDesigns services", read_only=True),
    Param('evaluate_namespace', '', 'also use every evaluate service under it',
          read_only=True),
    Param('run_drop_service', '', "'' = next to the first evaluate service", read_only=True),
    Param('request_size', 1024, '[designs] per evaluate request'),
    Param('service_timeout', 300.0, '[s] for one request, before it is re-sent'),
    Param('retries', 3, 're-sends of a design before it is reported failed'),
    Param('hang_timeout', 10.0, '[s] a simulator silent this long on /diagnostics while it '
          'holds work is hung: the work is re-sent; 0 = never'),
    Param('wait_log_period', 5.0, "[s] between 'waiting for simulators' log lines"),
    Param('startup_grace', 10.0, '[s] the first batch waits this long for every simulator',
          read_only=True),
    Param('publish_drops', True, 'full drops of the baselines and knee designs'),
]


@dataclass(frozen=True)
class OptimiserSettings:
    """What the runtime parameters set, validated; a change applies from the next request
    (evaluation settings) or the next optimisation (config files, publish_drops)."""
    scm_config: str
    gear_config: str
    request_size: int
    service_timeout: float   # [s]
    retries: int
    hang_timeout: float      # [s], 0 = off
    wait_log_period: float   # [s]
    publish_drops: bool

    @classmethod
    def from_parameters(cls, values: dict) -> 'OptimiserSettings':
        check(values, [('request_size', lambda v: v >= 1, '>= 1'),
                       ('service_timeout', finite_positive, 'a time > 0'),
                       ('retries', lambda v: v >= 0, '>= 0'),
                       ('hang_timeout', finite_non_negative, 'a time >= 0 (0 = off)'),
                       ('wait_log_period', finite_positive, 'a time > 0')])
        return cls(**{f.name: values[f.name] for f in fields(cls)})


class OptimiserNode(Node):

    def __init__(self, *, context=None) -> None:
        """`context`: an rclpy context other than the default one (tests, several nodes)."""
        super().__init__('optimiser', namespace='/landing_gear', context=context)
        values = declare(self, PARAMS)
        self.settings = OptimiserSettings.from_parameters(values)
        self.run_name = values['run_name'] or default_run_name()
        # Not inside the bag directory: the recorder never reuses a bag, and a restart under
        # the same run name must find the state of the run it resumes.
        self.state_dir = Path(values['state_dir'] or state_dir(values['bags_dir'], self.run_name))
        self.checkpoint = None if values['checkpoint'] == 'none' else Path(
            values['checkpoint'] or self.state_dir / 'scm_checkpoint.bin')
        self.evaluate_services = [s for s in values['evaluate_services'] if s]
        namespace = values['evaluate_namespace']
        if not self.evaluate_services and not namespace:
            raise LgError('evaluate_services is empty: name at least one simulator service '
                          'or set evaluate_namespace')
        run_drop = values['run_drop_service'] or (
            self.evaluate_services[0].rsplit('/', 1)[0] if self.evaluate_services
            else '/landing_gear/simulator') + '/run_drop'
        self.drop_ids = DropIds(None if self.checkpoint is None
                                else self.state_dir / 'drop_ids')
        self.stopping = threading.Event()
        self.busy = threading.Lock()
        self.group = ReentrantCallbackGroup()
        settings = self.settings
        heartbeats = Heartbeats(self, self.group)
        self.evaluator = ServiceEvaluator(
            self, self.evaluate_services, request_size=settings.request_size,
            timeout=settings.service_timeout, retries=settings.retries,
            log_period=settings.wait_log_period, allocate_ids=self.drop_ids.take,
            on_status=self._on_status, cancelled=self._cancelled, callback_group=self.group,
            discover_namespace=namespace, startup_grace=values['startup_grace'],
            heartbeats=heartbeats, hang_timeout=settings.hang_timeout)
        self.run_drop = DropPublisher(self, run_drop, on_status=self._on_status,
                                      cancelled=self._cancelled, callback_group=self.group,
                                      heartbeats=heartbeats, hang_timeout=settings.hang_timeout)
        self.progress_pub = self.create_publisher(ScmProgress, 'scm/progress', progress_qos())
        self.pareto_pub = self.create_publisher(ParetoSet, 'scm/pareto', latched_qos())
        self.config_pub = self.create_publisher(String, 'run_config', latched_qos())
        self.action = ActionServer(self, Optimise, 'optimise', self._execute,
                                   goal_callback=self._on_goal, cancel_callback=self._on_cancel,
                                   callback_group=self.group)
        self._goal = None
        self._last_progress = ScmProgress()
        self._status = IDLE               # the latest ScmProgress status, for /diagnostics
        self._evaluated = Rate()
        self._in_flight = 0               # designs of the batch at the simulators
        self._last_error = ''
        self.diagnostics = NodeDiagnostics(self, self._health)
        self._worker = None
        self._drops_per_design = 1        # of the run under way
        on_set(self, PARAMS, self._apply)
        if values['autostart']:
            self._worker = threading.Thread(target=self._autostart, daemon=True)
            self._worker.start()
        self.get_logger().info(f'run {self.run_name!r}: evaluating on {", ".join(self.evaluate_services)}')

    def _apply(self, values: dict) -> None:
        """A parameter set: config files must load; evaluation settings apply at once."""
        from lg_ros.model import load_gear_params
        from lg_ros.scm import load_scm_config

        settings = OptimiserSettings.from_parameters(values)
        if settings.scm_config and settings.scm_config != self.settings.scm_config:
            load_scm_config(settings.scm_config)
        if settings.gear_config and settings.gear_config != self.settings.gear_config:
            load_gear_params(settings.gear_config)
        evaluator = self.evaluator
        evaluator.request_size, evaluator.timeout = settings.request_size, settings.service_timeout
        evaluator.retries, evaluator.log_period = settings.retries, settings.wait_log_period
        evaluator.hang_timeout = self.run_drop.hang_timeout = settings.hang_timeout
        self.settings = settings

    # -- action -------------------------------------------------------------------------
    def _on_goal(self, goal_request) -> GoalResponse:
        if self.busy.locked():
            self.get_logger().warning('an optimisation is running; goal rejected')
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    def _on_cancel(self, goal_handle) -> CancelResponse:
        return CancelResponse.ACCEPT

    def _cancelled(self) -> bool:
        goal = self._goal
        return self.stopping.is_set() or (goal is not None and goal.is_cancel_requested)

    def _execute(self, goal_handle):
        self._goal = goal_handle
        try:
            request = goal_handle.request
            result = self.optimise(request.config_path, request.config_yaml,
                                   feedback=goal_handle.publish_feedback,
                                   cases_path=request.cases_path, cases_yaml=request.cases_yaml)
        finally:
            self._goal = None
        if goal_handle.is_cancel_requested and not result.success:
            goal_handle.canceled()
        elif result.success:
            goal_handle.succeed()
        else:
            goal_handle.abort()
        return result

    def _autostart(self) -> None:
        result = self.optimise('', '')
        if result.success:
            self.get_logger().info('autostart run done: '
                                   f'{counted(result.pareto.n_points, "Pareto point")}')

    # -- the run ------------------------------------------------------------------------
    def optimise(self, config_path: str, config_yaml: str, feedback=None, cases_path: str = '',
                 cases_yaml: str = '') -> Optimise.Result:
        result = Optimise.Result()
        with self.busy:
            started = time.perf_counter()
            try:
                self._run(config_path, config_yaml, feedback, result,
                          _load_cases(cases_path, cases_yaml))
                result.success = True
            except EvaluationCancelled as exc:
                result.message = f'cancelled: {exc}'
                kept = ('no checkpoint is kept (checkpoint: none)' if self.checkpoint is None
                        else f'{self.checkpoint} keeps what was evaluated; the same run_name '
                             'resumes from it')
                self.get_logger().warning(f'optimisation stopped ({exc}); {kept}')
                self._publish_progress('failed', feedback)
            except (LgError, OSError, ValueError) as exc:
                result.message = str(exc)
                self._last_error = result.message
                self.get_logger().error(f'optimisation failed: {exc}')
                self._publish_progress('failed', feedback)
            except Exception as exc:  # noqa: BLE001 - a bug fails the goal, not the node
                result.message = f'internal error: {exc!r}'
                self._last_error = result.message
                self.get_logger().error(f'optimisation failed: {exc!r}\n'
                                        f'{traceback.format_exc()}')
                self._publish_progress('failed', feedback)
            result.wall_time = time.perf_counter() - started
        return result

    def _run(self, config_path: str, config_yaml: str, feedback, result, cases=None) -> None:
        from lg_ros.gear_problem import GearProblem
        from lg_ros.model import load_gear_params
        from lg_ros.scm import knee_set, load_scm_config, optimise

        path = config_path or self.settings.scm_config or None
        config = load_scm_config(path, config_yaml or None)
        gear_file = self.settings.gear_config or config.gear_config or None
        gear = load_gear_params(gear_file)
        self._last_progress = ScmProgress(levels=config.levels + 1, stage='map')
        self._publish_progress('running', feedback)
        # Building the problem simulates the baseline once (its objectives normalise SCM's):
        # a DropResult of its own in the bag, which SCM's evaluation count does not include.
        first_id = self.drop_ids.next
        submit_cases = None if cases is None else _cases_over(self._submit_conditions, gear)
        problem = GearProblem.from_baseline_drop(
            gear, config.model, config.tire_model, gas_volume=config.gas_volume,
            evaluate_batch=self._evaluate_batch, submit_batch=self._submit_batch, cases=cases,
            evaluate_cases=submit_cases and (lambda *a: submit_cases(*a).result()),
            submit_cases=submit_cases)
        self._drops_per_design = problem.drops_per_design
        scales_drops = list(range(first_id, self.drop_ids.next))
        run_config = {
            'run_name': self.run_name, 'scm_config_path': str(path or ''),
            'scm': _plain(asdict(config)), 'gear': gear.to_dict(),
            'gas_volume': config.gas_volume, 'baseline_design': problem.baseline_design.tolist(),
            'objective_scales': problem.scales.tolist(), 'evaluate_services': self.evaluate_services,
            'drops': {'objective_scales': scales_drops},
        }
        if cases is not None:
            run_config['cases'] = {'file': cases.source, **_plain(cases.to_dict())}
        self._publish_config(run_config)
        if self.checkpoint is not None:
            self.checkpoint.parent.mkdir(parents=True, exist_ok=True)
        scm = optimise(problem, checkpoint=None if self.checkpoint is None else
                       str(self.checkpoint), progress=lambda p: self._on_progress(p, feedback),
                       **config.scm_kwargs())
        if scm.n_resumed:
            self.get_logger().info(f'resumed {scm.n_resumed} designs from {self.checkpoint}; '
                                   f'evaluated {scm.n_evaluated_here} here, '
                                   f'{scm.n_in_flight} of them again (in flight when the '
                                   'last run stopped)')
        if cases is not None and not len(scm.pareto_x):
            raise LgError(f'no design in the box is feasible over the landing cases '
                          f'{cases.source}: each of the {scm.n_evaluations} evaluated fails a '
                          'case or breaks a constraint')
        knee = np.zeros(len(scm.pareto_x), dtype=bool)
        if len(scm.pareto_x):
            knee[knee_set(scm.pareto_f, config.knee_c, config.knee_k)] = True
        objectives = scm.pareto_f * problem.scales   # physical units
        pareto = pareto_msg(scm.pareto_x, objectives, problem.scales, knee,
                            self.get_clock().now().nanoseconds)
        self.pareto_pub.publish(pareto)
        result.pareto = pareto
        knee_indices = np.flatnonzero(knee).tolist()
        result.knee_indices = knee_indices
        drops = int(scm.n_evaluations) * problem.drops_per_design
        result.evaluations = drops
        result.cache_hits = int(scm.n_cache_hits)
        self.get_logger().info(f'Pareto set: {len(scm.pareto_x)} points, {knee.sum()} knee; '
                               f'{scm.n_evaluations} evaluations ({drops} drops), '
                               f'{scm.n_cache_hits} cache hits')
        if self.settings.publish_drops:
            run_config['drops'].update(self._publish_drops(problem, config, scm.pareto_x, knee,
                                                             feedback))
        run_config['result'] = {'evaluations': int(scm.n_evaluations), 'drops': drops,
                                'evaluated_here': int(scm.n_evaluated_here),
                                'cache_hits': int(scm.n_cache_hits),
                                'wall_time': float(scm.wall_time),
                                'n_pareto': int(len(scm.pareto_x)),
                                'knee_indices': knee_indices,
                                'candidates_per_level': scm.candidates_per_level,
                                'evaluation_shares': dict(self.evaluator.shares)}
        self._publish_config(run_config)
        self._publish_progress('done', feedback, evaluations=drops,
                               cache_hits=scm.n_cache_hits)

    def _publish_drops(self, problem, config, designs, knee, feedback) -> dict:
        """Full drops in the bag: both baselines (the gear as loaded) and each knee design.
        With landing cases the baseline and every knee design drop in each case (named
        under drops.cases), and the main entries are those of the first limit case, where
        the conventional baseline drops too. Progress goes out under stage 'drops',
        counting them (each takes seconds)."""
        from lg_ros.nodes.landing_condition import request_condition
        Tf = problem.params.Tf
        if problem.cases is None:
            conditions = {'': {}}
        else:
            conditions = {case.name: request_condition(g, problem.baseline_params)
                          for case, g in zip(problem.cases.cases, problem.case_gears)}
        primary = '' if problem.cases is None else problem.cases.cases[problem.cases.limit[0]].name
        per_case = {name: {'improved_baseline': None, 'knee': {}} for name in conditions}
        runs = [(per_case[primary], 'conventional_baseline', problem.baseline_design,
                 *CONVENTIONAL, 0.0, conditions[primary])]
        for name, condition in conditions.items():
            runs.append((per_case[name], 'improved_baseline', problem.baseline_design,
                         *IMPROVED, 0.0, condition))
            runs += [(per_case[name]['knee'], int(i), designs[i], problem.model,
                      problem.tire_model, config.gas_volume, condition)
                     for i in np.flatnonzero(knee)]
        progress = self._last_progress      # what every later report copies
        progress.stage, progress.cells_done, progress.cells_total = 'drops', 0, len(runs)
        self._publish_progress('running', feedback)
        for where, name, design, model, tire, gas_volume, condition in runs:
            where[name] = self._run_drop(design, model, tire, gas_volume, Tf, condition)
            progress.cells_done += 1
            self._publish_progress('running', feedback)
        main = per_case[primary]
        drops = {key: main[key] for key in ('conventional_baseline', 'improved_baseline', 'knee')}
        if problem.cases is not None:
            drops['primary_case'] = primary
            drops['cases'] = {name: {'improved_baseline': named['improved_baseline'],
                                     'knee': named['knee']} for name, named in per_case.items()}
        return drops

    def _evaluate_batch(self, params, designs, model: str = 'flexible',
                        tire_model: str | None = None):
        return self._submit_batch(params, designs, model, tire_model).result()

    def _submit_batch(self, params, designs, model: str = 'flexible',
                      tire_model: str | None = None) -> Deferred:
        """The evaluator's submit (of the gear's own condition at params.V0), counted."""
        return self._submit_conditions([{'gas_volume': float(params.V0)}], designs, model,
                                       tire_model).then(lambda evaluations: evaluations[0])

    def _submit_conditions(self, conditions, designs, model: str = 'flexible',
                           tire_model: str | None = None) -> Deferred:
        """The evaluator's submit_conditions, counting the drops in flight and done for
        /diagnostics."""
        self._in_flight = len(designs) * len(conditions)
        try:
            submitted = self.evaluator.submit_conditions(conditions, designs, model, tire_model)
        except BaseException:
            self._in_flight = 0
            raise

        def finish():
            try:
                evaluations = submitted.result()
            finally:
                self._in_flight = 0
            self._evaluated.add(len(designs) * len(conditions))
            return evaluations
        return Deferred(finish)

    def _run_drop(self, design, model: str, tire: str, gas_volume: float, Tf: float,
                  condition: dict | None = None) -> int:
        drop_id = self.drop_ids.take(1)[0]
        request = RunDrop.Request(design=np.asarray(design, float).tolist(), model=model,
                                  tire_model=tire, publish=True, drop_id=drop_id,
                                  gas_volume=float(gas_volume), **(condition or {}))
        response = self.run_drop(request, log_period=lambda: self.settings.wait_log_period,
                                 deadline=drop_deadline(self.settings.service_timeout, Tf))
        if not response.ok:
            self._last_error = f'drop {drop_id} failed: {response.error}'
            self.get_logger().warning(self._last_error)
        return drop_id

    # -- outputs ------------------------------------------------------------------------
    def _on_progress(self, progress, feedback) -> None:
        # drops, not designs: a design drops once per landing case (the polish counts drops)
        per = self._drops_per_design
        scale = per if progress.stage == 'polish' else 1
        msg = ScmProgress(level=progress.level, levels=progress.n_levels,
                          cells_done=progress.cells_done * scale,
                          cells_total=progress.cells_total * scale,
                          evaluations=progress.evaluations * per, cache_hits=progress.cache_hits,
                          pareto_candidates=progress.candidates, elapsed=progress.elapsed,
                          status='running', stage=progress.stage)
        self._last_progress = msg
        self._emit(msg, feedback)

    def _on_status(self, status: str) -> None:
        goal = self._goal
        self._publish_progress(status, goal.publish_feedback if goal is not None else None)

    def _publish_progress(self, status: str, feedback, **fields) -> None:
        last = self._last_progress
        msg = ScmProgress(level=last.level, levels=last.levels, cells_done=last.cells_done,
                          cells_total=last.cells_total, evaluations=last.evaluations,
                          cache_hits=last.cache_hits, pareto_candidates=last.pareto_candidates,
                          elapsed=last.elapsed, status=status, stage=last.stage)
        for name, value in fields.items():
            setattr(msg, name, int(value))
        self._emit(msg, feedback)

    def _emit(self, msg: ScmProgress, feedback) -> None:
        self._status = msg.status
        msg.header.stamp = self.get_clock().now().to_msg()
        self.progress_pub.publish(msg)
        if feedback is not None:
            fb = Optimise.Feedback()
            fb.progress = msg
            feedback(fb)

    def _publish_config(self, run_config: dict) -> None:
        self.config_pub.publish(String(data=yaml.safe_dump(run_config, sort_keys=False)))

    def _health(self) -> Health:
        status = self._status if self.busy.locked() or self._status in ('done', 'failed') \
            else IDLE
        level = ERROR if status == 'failed' else WARN if status.startswith('waiting') else OK
        return Health(level=level, message=status + (f'; {self._last_error}'
                                                     if level == ERROR else ''),
                      values={'status': status, 'evaluations': self._evaluated.count,
                              'evaluations_per_s': self._evaluated.per_second(),
                              'queue_depth': self._in_flight,
                              'last_error': self._last_error})

    def on_shutdown(self, executor) -> None:
        """Stop a running optimisation (its checkpoint stays) and let its thread finish."""
        self.stopping.set()
        deadline = time.monotonic() + 30.0
        while self.busy.locked() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        # The last run_config, Pareto set and 'done' were published just before the goal's
        # result: a stop right after it must not take them from the recorder.
        deadline = time.monotonic() + 5.0      # for all three (a dead reader never acks)
        for publisher in (self.config_pub, self.pareto_pub, self.progress_pub):
            wait_for_all_acked(publisher, max(0.0, deadline - time.monotonic()))
        self.diagnostics.final_report()


def _load_cases(path: str, text: str):
    """The goal's landing cases: its inline YAML, else its file; None for neither."""
    from lg_ros.cases import cases_from_yaml, load_cases
    if text:
        return cases_from_yaml(text, 'the goal\'s cases_yaml')
    return load_cases(path) if path else None


def _cases_over(submit_conditions, base):
    """submit_cases for GearProblem: each case's gear asked of the simulators (whose gear is
    `base`) by the request fields that differ from it."""
    from lg_ros.nodes.landing_condition import request_condition

    def submit(gears, designs, model='flexible', tire_model=None):
        conditions = [{**request_condition(g, base), 'gas_volume': float(g.V0)} for g in gears]
        return submit_conditions(conditions, designs, model, tire_model)
    return submit


def _plain(value):
    """YAML-safe copy: tuples as lists."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def main(args: list[str] | None = None) -> int:
    # On stopping, the optimiser waits for its last run_config, Pareto set and reports to be
    # acknowledged. Fast DDS's synchronous mode leaves the acknowledgement to the writer's
    # periodic heartbeat (seconds: the stop took 4.0 s against 1.1 s); in asynchronous mode
    # the sender thread asks for it at once. A user's own setting wins.
    os.environ.setdefault('RMW_FASTRTPS_PUBLICATION_MODE', 'ASYNCHRONOUS')
    return run_node(OptimiserNode, args, executor='multi', name='optimiser_node')


if __name__ == '__main__':
    raise SystemExit(main())
