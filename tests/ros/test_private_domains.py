"""private_domain_id: a ROS_DOMAIN_ID nobody on the host uses, reserved for the process that
picked it until it exits or releases it, so runs started at the same moment (pytest-xdist
workers, two `lg pipeline` runs) never share a graph."""
from __future__ import annotations

import multiprocessing

from lg_ros.pipeline.processes import _reserve, private_domain_id, release_domain_id

PICKERS = 50   # of 200 domains: without the reservation, two would almost surely collide


def _pick(start, picked, done) -> None:
    start.wait()
    picked.put(private_domain_id())
    done.wait()                   # hold the reservation until every picker has picked


def test_pickers_started_together_get_distinct_domains() -> None:
    fork = multiprocessing.get_context('fork')
    start, done, picked = fork.Event(), fork.Event(), fork.Queue()
    pickers = [fork.Process(target=_pick, args=(start, picked, done)) for _ in range(PICKERS)]
    for p in pickers:
        p.start()
    start.set()
    try:
        domains = [picked.get(timeout=60) for _ in pickers]
    finally:
        done.set()
        for p in pickers:
            p.join(timeout=30)
    assert len(set(domains)) == PICKERS, sorted(domains)
    assert all(1 <= d <= 200 for d in domains)


def test_a_held_domain_is_not_reserved_elsewhere_until_released() -> None:
    mine = private_domain_id()
    assert _in_a_child(_reserve, mine) is False
    release_domain_id(mine)
    assert _in_a_child(_reserve, mine) is True


def _in_a_child(fn, *args):
    """fn(*args) in a child forked now (it inherits what this process holds at the fork)."""
    with multiprocessing.get_context('fork').Pool(1) as pool:
        return pool.apply(fn, args)
