"""The recorder's QoS rule, without DDS: the subscription `recording_qos` asks is matched by
every publisher it was fitted to (`refused_offer` says why DDS would refuse one), strongest
first, and a later weaker publisher is named."""
from __future__ import annotations

import itertools

import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from lg_ros.nodes.qos import recording_qos, refused_offer

RELIABILITY = (ReliabilityPolicy.RELIABLE, ReliabilityPolicy.BEST_EFFORT)
DURABILITY = (DurabilityPolicy.TRANSIENT_LOCAL, DurabilityPolicy.VOLATILE)
PROFILES = [QoSProfile(depth=10, reliability=r, durability=d)
            for r, d in itertools.product(RELIABILITY, DURABILITY)]


@pytest.mark.parametrize('volatile', [False, True])
@pytest.mark.parametrize('offered', [list(c) for n in (1, 2, 3)
                                     for c in itertools.combinations(PROFILES, n)])
def test_every_publisher_fitted_to_is_matched_at_the_strongest_policy(offered, volatile):
    asked = recording_qos(offered, volatile=volatile)
    assert [refused_offer(asked, q) for q in offered] == [''] * len(offered)
    reliable = all(q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
    latched = all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
    assert (asked.reliability == ReliabilityPolicy.RELIABLE) == reliable
    assert (asked.durability == DurabilityPolicy.TRANSIENT_LOCAL) == (latched and not volatile)


def test_a_weaker_later_publisher_is_refused_and_says_why():
    strong = recording_qos([PROFILES[0]])           # reliable, transient-local
    assert refused_offer(strong, PROFILES[1]) == \
        'it offers volatile and the subscription asks transient-local'
    assert refused_offer(strong, PROFILES[3]) == \
        'it offers best effort and the subscription asks reliable'
    assert refused_offer(recording_qos([PROFILES[0]], volatile=True), PROFILES[1]) == ''
