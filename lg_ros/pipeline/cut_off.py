"""An optimiser cut off from simulators that are alive is restarted like a hung one.

A process started in place of a SIGKILLed one takes over the dead one's Fast DDS
participant, ports included. Fast DDS 3.2's shared-memory transport can then leave the new
process listening on a port segment that a peer has meanwhile found unhealthy (the dead
process is still listed as a listener in it), removed and created anew under the same
name: the new process still sends, so its heartbeat goes on, but nothing sent to it on that
port arrives any more. Seen in about 1 in 10 runs of a SIGSTOPped, killed and restarted
optimiser: its /proc/<pid>/maps held `/dev/shm/fastdds_port<N> (deleted)` while the
simulator's held the new `fastdds_port<N>`, and it said 'waiting for simulators' for ever
beside a simulator that heartbeated and was idle (eProsima/Fast-DDS#5469 is this bug's
family). Service clients made anew in the same process did not help. A process started
once more opens the port's current segment, so the cure is the hung node's: kill it and
start it again, under the same restart policy.

`CutOffWatch` finds it: the optimiser's heartbeat has said 'waiting for simulators' for
`after` s of a live simulator's life. Of the two, the newer process is suspected and
restarted: it is the one that took over a dead one's ports. So an optimiser restarted
after its simulators is restarted again; a simulator restarted after the optimiser is,
once it has had `after` s of its own to answer. The pipeline's goal can be lost to it the
same way: an optimiser whose heartbeat says 'idle' for `after` s after the goal was sent
(and of its own process's life) never got the goal, and is restarted too.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence

CUT_OFF_AFTER = 30.0    # [s] at least; a restarted optimiser found its simulator in 4 s
CUT_OFF_HANGS = 3.0     # ... and at least this many hang_timeouts
OPTIMISER = 'optimiser'


def cut_off_after(hang_timeout: float) -> float:
    """[s] of 'waiting for simulators' beside a live simulator that make one of the two
    cut off."""
    return max(CUT_OFF_AFTER, CUT_OFF_HANGS * hang_timeout)


class CutOffWatch:
    """`watch(name, now)`: why node `name` (the optimiser or one of `simulators`) must be
    restarted although it heartbeats, or None. `status(name)`: the `status` value of its
    latest report (None: none); `launched(name)`: the monotonic start time of its current
    process; `alive(name, now)`: its current process heartbeats and is not hung;
    `goal_sent()`: when the pipeline first sent its goal (None: not yet)."""

    def __init__(self, simulators: Sequence[str], after: float,
                 status: Callable[[str], str | None], launched: Callable[[str], float],
                 alive: Callable[[str, float], bool],
                 goal_sent: Callable[[], float | None] = lambda: None) -> None:
        from lg_ros.nodes.evaluation.waiting import IDLE, WAITING   # the package imports rclpy
        self.waiting, self.idle = WAITING, IDLE
        self.simulators, self.after = list(simulators), float(after)
        self._status, self._launched, self._alive = status, launched, alive
        self._goal_sent = goal_sent
        self._process: float | None = None     # the launch time of the optimiser watched
        self._waiting_since: float | None = None  # since when it says it waits
        self._idle_since: float | None = None     # since when it says it is idle

    def __call__(self, name: str, now: float) -> str | None:
        if name == OPTIMISER:
            self._track(now)
            unaccepted = self._unaccepted(now)
            if unaccepted is not None:
                return unaccepted
        since = self._waiting_since
        if since is None or not self._alive(OPTIMISER, now) \
                or (name != OPTIMISER and name not in self.simulators):
            return None
        optimiser = self._launched(OPTIMISER)
        if name == OPTIMISER:
            older = [s for s in self.simulators
                     if self._launched(s) < optimiser and self._unreached(s, since, now)]
            if not older:
                return None
            return (f'cut off: {self.waiting} for {now - since:.0f} s while '
                    f'{", ".join(older)} heartbeat{"s" if len(older) == 1 else ""}')
        if self._launched(name) > optimiser and self._unreached(name, since, now):
            return (f'cut off: unreached by the optimiser ({self.waiting}) for '
                    f'{now - max(since, self._launched(name)):.0f} s while it heartbeats')
        return None

    def _track(self, now: float) -> None:
        """Since when the optimiser's current process has said it waits, and since when it has
        said it is idle (each None while it does not)."""
        launched = self._launched(OPTIMISER)
        if launched != self._process:
            self._process, self._waiting_since, self._idle_since = launched, None, None
        # a report counts from the current process only, which alive() says has been heard
        status = self._status(OPTIMISER) if self._alive(OPTIMISER, now) else None
        if status != self.waiting:
            self._waiting_since = None
        elif self._waiting_since is None:
            self._waiting_since = now
        if status != self.idle:
            self._idle_since = None
        elif self._idle_since is None:
            self._idle_since = now

    def _unaccepted(self, now: float) -> str | None:
        """Why the optimiser never got the goal: idle for `after` s since the goal was sent
        and since its current process said so; None while that is not the case."""
        sent = self._goal_sent()
        if sent is None or self._idle_since is None:
            return None
        idle = now - max(sent, self._idle_since)
        return f'cut off: idle for {idle:.0f} s after the goal was sent' \
            if idle >= self.after else None

    def _unreached(self, simulator: str, since: float, now: float) -> bool:
        """`simulator` heartbeats, and the optimiser has waited for `after` s of its life."""
        return (self._alive(simulator, now)
                and now - max(since, self._launched(simulator)) >= self.after)
