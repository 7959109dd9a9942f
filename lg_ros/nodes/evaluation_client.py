"""`evaluate_designs` over the EvaluateDesigns services of one or more simulators.

`ServiceEvaluator` has the signature and result of `lg_ros.model.evaluate_designs`, so
`GearProblem(evaluate_batch=...)` runs unchanged over ROS. Each batch is cut into requests
of at most `request_size` designs, dealt to every live simulator in proportion to its
measured designs/s. A request that times out or fails is re-sent elsewhere; while no
simulator is up the evaluator waits and says so, and never gives up on its own. It blocks
the calling thread on futures that an executor spinning in another thread completes.
"""
from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from lg_ros.errors import LgError
from lg_ros.model import METRIC_NAMES, Evaluation
from lg_ros.nodes.qos import service_qos
from lg_ros.scale.deadlines import request_deadline
from lg_ros.scale.discovery import discover_evaluate_services
from lg_ros.scale.probation import Probation


class EvaluationCancelled(LgError):
    """The optimisation was cancelled or the node is shutting down."""


@dataclass
class Simulator:
    service: str
    client: object
    designs_per_s: float = math.nan   # running estimate; NaN until its first answer

    def observe(self, designs: int, seconds: float) -> None:
        speed = designs / max(seconds, 1e-6)
        self.designs_per_s = speed if math.isnan(self.designs_per_s) else \
            0.5 * self.designs_per_s + 0.5 * speed


def proportional_split(total: int, speeds: Sequence[float]) -> list[int]:
    """Shares of `total` in proportion to `speeds` (NaN = the mean of the known ones)."""
    known = [s for s in speeds if not math.isnan(s)]
    fill = sum(known) / len(known) if known else 1.0
    weights = np.array([fill if math.isnan(s) else s for s in speeds], dtype=float)
    raw = total * weights / weights.sum()
    shares = np.floor(raw).astype(int)
    for i in np.argsort(raw - shares)[::-1][:total - shares.sum()]:
        shares[i] += 1
    return shares.tolist()


class ServiceEvaluator:

    def __init__(self, node, services: Sequence[str], *, request_size: int = 256,
                 timeout: float = 120.0, retries: int = 3, log_period: float = 5.0,
                 allocate_ids: Callable[[int], Sequence[int]] | None = None,
                 on_status: Callable[[str], None] | None = None,
                 cancelled: Callable[[], bool] = lambda: False, callback_group=None,
                 discover_namespace: str = '') -> None:
        from lg_interfaces.srv import EvaluateDesigns
        if not services and not discover_namespace:
            raise LgError('no evaluate services given')
        self._srv = EvaluateDesigns
        self._log = node.get_logger()
        # Issue 6: simulators under discover_namespace join as they appear; one that failed
        # gets work again only once it answers a ping (see lg_ros.scale.probation).
        self._node, self._namespace, self._group = node, discover_namespace, callback_group
        self.probation = Probation(EvaluateDesigns, logger=self._log)
        self._deadlines: dict[object, float] = {}   # future -> monotonic time it is lost at
        self.simulators = [Simulator(name, node.create_client(
            EvaluateDesigns, name, callback_group=callback_group, qos_profile=service_qos()))
            for name in services]
        self.request_size = max(1, int(request_size))
        self.timeout = float(timeout)
        self.retries = int(retries)
        self.log_period = float(log_period)
        self._allocate_ids = allocate_ids
        self._on_status = on_status or (lambda status: None)
        self._cancelled = cancelled
        self._wake = threading.Condition()
        self.shares: dict[str, int] = {s.service: 0 for s in self.simulators}
        self.resent = 0

    # GearProblem calls this exactly like lg_ros.model.evaluate_designs.
    def __call__(self, params, designs, model: str = 'flexible',
                 tire_model: str | None = None) -> Evaluation:
        designs = np.ascontiguousarray(designs, dtype=float).reshape(-1, 4)
        n = len(designs)
        objectives = np.full((n, 4), np.nan)
        metrics = np.full((n, len(METRIC_NAMES)), np.nan)
        ok = np.zeros(n, dtype=bool)
        errors = [''] * n
        ids = np.asarray(self._allocate_ids(n) if self._allocate_ids else [], dtype=np.int64)
        attempts = np.zeros(n, dtype=int)
        pending = np.arange(n)
        while pending.size:
            live = self._wait_for_simulators()
            calls = self._send(live, pending, designs, ids, model, tire_model or '',
                               float(params.V0))
            failed = []
            for sim, rows, future, sent in self._collect(calls):
                response = future.result() if future.done() else None
                if response is not None and self._store(response, rows, objectives, metrics,
                                                        ok, errors):
                    sim.observe(len(rows), time.monotonic() - sent)
                    self.shares[sim.service] += len(rows)
                    continue
                self.probation.fail(sim)
                if response is not None:   # a wrong answer counts; silence is only re-sent
                    attempts[rows] += 1
                failed.append(rows)
            pending = np.concatenate(failed) if failed else np.zeros(0, dtype=int)
            given_up = pending[attempts[pending] > self.retries]
            for i in given_up:
                errors[i] = f'no simulator answered in {self.retries + 1} attempts'
            pending = pending[attempts[pending] <= self.retries]
            self.resent += pending.size
        return Evaluation(objectives=objectives, ok=ok, errors=errors,
                          metrics={name: metrics[:, j] for j, name in enumerate(METRIC_NAMES)},
                          bottomed=np.array(['bottomed' in e for e in errors], dtype=bool),
                          designs=designs, model=model, tire_model=tire_model or '')

    # -- simulators ---------------------------------------------------------------------
    def _live(self) -> list[Simulator]:
        known = {s.service for s in self.simulators}
        for name in discover_evaluate_services(self._node, self._namespace) \
                if self._namespace else []:
            if name not in known:
                self._log.info(f'found simulator {name}')
                self.simulators.append(Simulator(name, self._node.create_client(
                    self._srv, name, callback_group=self._group,
                    qos_profile=service_qos())))
                self.shares[name] = 0
        return [s for s in self.simulators
                if self.probation.usable(s) and s.client.service_is_ready()]

    def _wait_for_simulators(self) -> list[Simulator]:
        started, last_log = time.monotonic(), -math.inf
        while not (live := self._live()):
            if self._cancelled():
                raise EvaluationCancelled('cancelled while waiting for simulators')
            now = time.monotonic()
            # A second's grace: a service just discovered by another node may take as long.
            if now - started > 1.0 and now - last_log >= self.log_period:
                if math.isinf(last_log):
                    self._on_status('waiting for simulators')
                self._log.warning(f'waiting for simulators ({now - started:.0f} s): '
                                  + ', '.join(s.service for s in self.simulators))
                last_log = now
            time.sleep(0.05)
        if not math.isinf(last_log):
            self._log.info('simulators up: ' + ', '.join(s.service for s in live))
            self._on_status('running')
        return live

    # -- requests -----------------------------------------------------------------------
    def _send(self, live, pending, designs, ids, model, tire, gas_volume):
        """Requests of at most request_size rows, dealt in proportion to speed."""
        calls = []
        shares = proportional_split(len(pending), [s.designs_per_s for s in live])
        start = 0
        for sim, share in zip(live, shares):
            first = len(calls)   # this simulator's requests queue behind each other
            for lo in range(start, start + share, self.request_size):
                rows = pending[lo:min(lo + self.request_size, start + share)]
                request = self._srv.Request(
                    designs=designs[rows].ravel().tolist(), n_designs=len(rows), model=model,
                    tire_model=tire, gas_volume=gas_volume,
                    drop_ids=ids[rows].tolist() if ids.size else [])
                future = sim.client.call_async(request)
                future.add_done_callback(self._notify)
                self._deadlines[future] = time.monotonic() + request_deadline(
                    len(calls) - first + 1, self.timeout)
                calls.append((sim, rows, future, time.monotonic()))
            start += share
        return calls

    def _notify(self, _future) -> None:
        with self._wake:
            self._wake.notify_all()

    def _collect(self, calls):
        """Yield each call once it is answered, timed out, or its service is gone."""
        waiting = list(calls)
        while waiting:
            if self._cancelled():
                for sim, _, future, _ in waiting:
                    sim.client.remove_pending_request(future)
                    self._deadlines.pop(future, None)
                raise EvaluationCancelled('cancelled during an evaluation')
            now, still = time.monotonic(), []
            for call in waiting:
                sim, rows, future, sent = call
                lost_at = self._deadlines.get(future, sent + self.timeout)
                if future.done():
                    self._deadlines.pop(future, None)
                    yield call
                elif now > lost_at or not sim.client.service_is_ready():
                    self._deadlines.pop(future, None)
                    sim.client.remove_pending_request(future)
                    why = (f'no answer in {lost_at - sent:.1f} s' if now > lost_at
                           else 'service gone')
                    self._log.warning(f'{sim.service}: {why} with {len(rows)} designs; '
                                      're-sending them')
                    yield call
                else:
                    still.append(call)
            waiting = still
            if waiting:
                with self._wake:
                    if not any(call[2].done() for call in waiting):
                        self._wake.wait(0.05)

    def _store(self, response, rows, objectives, metrics, ok, errors) -> bool:
        n = len(rows)
        names = list(response.metric_names)
        if (len(response.objectives) != 4 * n or len(response.ok) != n
                or len(response.error) != n or len(response.metrics) != n * len(names)):
            self._log.error('malformed EvaluateDesigns response; re-sending its designs')
            return False
        objectives[rows] = np.reshape(response.objectives, (n, 4))
        ok[rows] = response.ok
        for i, err in zip(rows, response.error):
            errors[i] = err
        table = np.reshape(response.metrics, (n, len(names)))
        for j, name in enumerate(METRIC_NAMES):
            if name in names:
                metrics[rows, j] = table[:, names.index(name)]
        return True
