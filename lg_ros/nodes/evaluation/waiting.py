"""Waiting for simulators: said once on the status, logged every `log_period`, and
given up only when the run is cancelled."""
from __future__ import annotations

import math
import time
from collections.abc import Callable

from lg_ros.errors import LgError

WAITING, RUNNING = 'waiting for simulators', 'running'
IDLE = 'idle'        # the optimiser's status while it has no goal


class EvaluationCancelled(LgError):
    """The optimisation was cancelled or the node is shutting down."""


class WaitReport:
    """One wait, from construction to `end()`; call `tick()` in the waiting loop."""

    def __init__(self, log, on_status: Callable[[str], None], log_period: Callable[[], float],
                 cancelled: Callable[[], bool], grace: float = 1.0) -> None:
        """`log_period`: read at every tick, so that a parameter set applies mid-wait."""
        self._log, self._on_status, self._cancelled = log, on_status, cancelled
        self._log_period, self.grace = log_period, float(grace)
        self.started, self._last_log = time.monotonic(), -math.inf

    @property
    def said(self) -> bool:
        """True once the wait was announced (after `grace` s: a service just discovered by
        another node may take as long)."""
        return not math.isinf(self._last_log)

    def tick(self, missing: str) -> None:
        """Raise EvaluationCancelled if cancelled; else say and log the wait when due."""
        if self._cancelled():
            raise EvaluationCancelled('cancelled while waiting for simulators')
        now = time.monotonic()
        if now - self.started > self.grace and now - self._last_log >= self._log_period():
            if not self.said:
                self._on_status(WAITING)
            self._log.warning(f'{WAITING} ({now - self.started:.0f} s): {missing}')
            self._last_log = now

    def end(self, up: str) -> None:
        """The wait is over: back to 'running' if it was announced."""
        if self.said:
            self._log.info(f'simulators up: {up}')
            self._on_status(RUNNING)
