"""Evaluate one batch of designs across every live simulator, surviving the ones that die.

Each batch is split in proportion to each simulator's measured designs/s. A simulator that
does not answer within its deadline (a few times its expected time), or whose service
disappears, is put on probation and its designs go to the others in the next round; it
gets work again once it answers a ping (an empty request). When no simulator is up, the
client waits, reporting 'waiting for simulators', and carries on when one comes back:
the caller's state is never dropped.

The client blocks the calling thread on futures that an executor completes, so the node
must be spun by an executor in another thread (e.g. a MultiThreadedExecutor thread).
"""
from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

import numpy as np

from lg_ros.scale.shares import SpeedEstimate, proportional_split

EVALUATE_TYPE = 'lg_interfaces/srv/EvaluateDesigns'
N_VARIABLES = 4
N_OBJECTIVES = 4


@dataclass
class BatchResult:
    """Answers for a whole batch, in the order of its designs."""

    objectives: np.ndarray            # (B, 4); NaN where not ok
    ok: np.ndarray                    # (B,)
    errors: list[str]                 # (B,) '' where ok
    metric_names: list[str]
    metrics: np.ndarray               # (B, len(metric_names))
    shares: dict[str, int] = field(default_factory=dict)  # designs answered per simulator
    resent: int = 0                   # designs re-sent after a simulator failed


@dataclass
class _Simulator:
    service: str
    client: object
    speed: SpeedEstimate = field(default_factory=SpeedEstimate)
    on_probation: bool = False
    ping: object | None = None        # pending empty request while on probation
    ping_sent: float = 0.0


def discover_evaluate_services(node, namespace: str) -> list[str]:
    """Names of every EvaluateDesigns service under `namespace` in the ROS graph, sorted."""
    prefix = namespace.rstrip('/') + '/'
    return sorted(name for name, types in node.get_service_names_and_types()
                  if EVALUATE_TYPE in types and name.startswith(prefix))


class ShardedEvaluationClient:
    """Calls EvaluateDesigns on several simulators as if they were one."""

    def __init__(self, node, services: Iterable[str] = (), *, discover_namespace: str = '',
                 request_timeout_s: float = 120.0, min_timeout_s: float = 5.0,
                 timeout_slack: float = 4.0, ping_period_s: float = 1.0,
                 log_period_s: float = 5.0, on_status: Callable[[str], None] | None = None,
                 callback_group=None) -> None:
        from lg_interfaces.srv import EvaluateDesigns

        self._srv = EvaluateDesigns
        self._node = node
        self._log = node.get_logger()
        self._namespace = discover_namespace
        self._callback_group = callback_group
        self.request_timeout_s = request_timeout_s
        self.min_timeout_s = min_timeout_s
        self.timeout_slack = timeout_slack
        self.ping_period_s = ping_period_s
        self.log_period_s = log_period_s
        self._on_status = on_status or (lambda status: None)
        self._simulators: dict[str, _Simulator] = {}
        self._done = threading.Condition()
        self.resent_total = 0
        self.outages = 0
        for name in services:
            self._add(name)

    # -- simulators ---------------------------------------------------------------------
    def _add(self, service: str) -> None:
        if service not in self._simulators:
            client = self._node.create_client(self._srv, service,
                                              callback_group=self._callback_group)
            self._simulators[service] = _Simulator(service, client)

    def _discover(self) -> None:
        if self._namespace:
            for name in discover_evaluate_services(self._node, self._namespace):
                if name not in self._simulators:
                    self._log.info(f'found simulator {name}')
                    self._add(name)

    @property
    def services(self) -> list[str]:
        return list(self._simulators)

    def _notify(self, future) -> None:
        with self._done:
            self._done.notify_all()

    def _call(self, sim: _Simulator, request):
        future = sim.client.call_async(request)
        future.add_done_callback(self._notify)
        return future

    def _check_probation(self, sim: _Simulator, now: float) -> None:
        """Ping a simulator on probation; a reply puts it back to work."""
        if sim.ping is not None and sim.ping.done():
            sim.ping = None
            sim.on_probation = False
            self._log.info(f'simulator {sim.service} answers again')
            return
        if sim.ping is not None and now - sim.ping_sent > self.ping_period_s:
            sim.client.remove_pending_request(sim.ping)  # a dead server never answers
            sim.ping = None
        if sim.ping is None and sim.client.service_is_ready():
            sim.ping = self._call(sim, self._srv.Request(designs=[], n_designs=0))
            sim.ping_sent = now

    def _live(self) -> list[_Simulator]:
        now = time.monotonic()
        self._discover()
        for sim in self._simulators.values():
            if sim.on_probation:
                self._check_probation(sim, now)
        return [s for s in self._simulators.values()
                if not s.on_probation and s.client.service_is_ready()]

    def _wait_for_simulators(self) -> list[_Simulator]:
        live = self._live()
        if live:
            return live
        self.outages += 1
        started = time.monotonic()
        last_log = -np.inf
        self._on_status('waiting for simulators')
        while not live:
            now = time.monotonic()
            if now - last_log >= self.log_period_s:
                known = ', '.join(self._simulators) or f'none yet under {self._namespace}'
                self._log.warning(f'waiting for simulators ({now - started:.0f} s so far); '
                                  f'known: {known}')
                last_log = now
            with self._done:
                self._done.wait(0.1)
            live = self._live()
        self._log.info(f'simulators back after {time.monotonic() - started:.1f} s: '
                       + ', '.join(s.service for s in live))
        self._on_status('running')
        return live

    def _deadline(self, sim: _Simulator, n: int) -> float:
        expected = sim.speed.expected_seconds(n)
        if expected is None:
            return self.request_timeout_s
        return min(self.request_timeout_s, max(self.min_timeout_s, self.timeout_slack * expected))

    # -- evaluation ---------------------------------------------------------------------
    def evaluate(self, designs: np.ndarray, model: str = '', tire_model: str = '',
                 drop_ids=None) -> BatchResult:
        """Objectives, ok flags, errors and metrics of designs (B, 4), from any simulators.

        drop_ids (B,), if given, number the drops on the run's timeline whichever simulator
        runs them; a re-sent design keeps its id.
        """
        designs = np.ascontiguousarray(designs, dtype=np.float64).reshape(-1, N_VARIABLES)
        B = len(designs)
        ids = None if drop_ids is None else np.asarray(drop_ids, dtype=np.int64).reshape(B)
        out = BatchResult(np.full((B, N_OBJECTIVES), np.nan), np.zeros(B, bool), [''] * B,
                          [], np.zeros((B, 0)))
        pending = np.arange(B)
        while pending.size:
            live = self._wait_for_simulators()
            sizes = proportional_split(len(pending), [s.speed.designs_per_s for s in live])
            bounds = np.cumsum([0, *sizes])
            calls = []
            now = time.monotonic()
            for sim, lo, hi in zip(live, bounds[:-1], bounds[1:]):
                if hi > lo:
                    idx = pending[lo:hi]
                    request = self._srv.Request(designs=designs[idx].ravel().tolist(),
                                                n_designs=len(idx), model=model,
                                                tire_model=tire_model,
                                                drop_ids=[] if ids is None else ids[idx].tolist())
                    calls.append((sim, idx, self._call(sim, request), now,
                                  now + self._deadline(sim, len(idx))))
            lost = [idx for sim, idx, future, sent, deadline in self._collect(calls)
                    if not self._store(out, sim, idx, future, sent)]
            pending = np.concatenate(lost) if lost else np.zeros(0, int)
            if pending.size:
                out.resent += len(pending)
                self.resent_total += len(pending)
        return out

    def _collect(self, calls):
        """Wait until each call is answered, past its deadline, or its server gone."""
        waiting = list(calls)
        while waiting:
            now = time.monotonic()
            still = []
            for call in waiting:
                sim, idx, future, sent, deadline = call
                if future.done():
                    yield call
                elif now > deadline or not sim.client.service_is_ready():
                    sim.client.remove_pending_request(future)
                    why = (f'no answer within {deadline - sent:.1f} s' if now > deadline
                           else 'service gone')
                    self._log.warning(f'simulator {sim.service}: {why}; re-sending its '
                                      f'{len(idx)} designs to the others')
                    sim.on_probation = True
                    yield call
                else:
                    still.append(call)
            waiting = still
            if waiting:
                with self._done:
                    if not any(c[2].done() for c in waiting):
                        self._done.wait(0.05)

    def _store(self, out: BatchResult, sim: _Simulator, idx: np.ndarray, future,
               sent: float) -> bool:
        """Copy a response into out; False if there is none or it does not fit the request."""
        if not future.done() or future.result() is None:
            return False
        response = future.result()
        n = len(idx)
        names = list(response.metric_names)
        if (len(response.objectives) != N_OBJECTIVES * n or len(response.ok) != n
                or len(response.error) != n or len(response.metrics) != n * len(names)):
            self._log.error(f'simulator {sim.service} sent a malformed response; re-sending')
            sim.on_probation = True
            return False
        if not out.metric_names and names:
            out.metric_names = names
            out.metrics = np.full((len(out.ok), len(names)), np.nan)
        out.objectives[idx] = np.asarray(response.objectives, float).reshape(n, N_OBJECTIVES)
        out.ok[idx] = np.asarray(response.ok, bool)
        for i, err in zip(idx, response.error):
            out.errors[i] = err
        if names:
            metrics = np.asarray(response.metrics, float).reshape(n, len(names))
            columns = [names.index(name) for name in out.metric_names]
            out.metrics[idx] = metrics[:, columns]
        sim.speed.update(n, time.monotonic() - sent)
        out.shares[sim.service] = out.shares.get(sim.service, 0) + n
        return True
