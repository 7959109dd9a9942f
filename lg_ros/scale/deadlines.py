"""How long to wait for an evaluate request before calling its simulator lost.

The evaluator hands a simulator all its requests of a round at once, and the simulator
answers them one after the other, so the k-th request queued there is answered after k
requests' work: it gets k timeouts, and once the request before it is answered, at most
one more from then (the evaluator tightens it). (A deadline from the measured speed would spot a dead
simulator sooner, but on a loaded machine the speed changes under it, healthy requests
time out, their re-sends queue behind the abandoned originals and the round never ends.)
A SIGKILLed simulator is usually noticed earlier anyway: its service leaves the graph
when DDS declares its participant gone.
"""
from __future__ import annotations


def request_deadline(queued_requests: int, timeout: float) -> float:
    """Seconds to wait for the `queued_requests`-th request queued at one simulator."""
    return timeout * max(1, int(queued_requests))
