"""How a batch is split across simulators: by speed, whole designs, nothing lost."""
from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from fuzzing import fuzz_settings
from lg_ros.scale.shares import SpeedEstimate, proportional_split


def test_split_follows_speed() -> None:
    assert proportional_split(300, [100.0, 200.0]) == [100, 200]
    assert proportional_split(10, [1.0, 1.0, 1.0]) == [4, 3, 3]
    assert proportional_split(0, [5.0, 7.0]) == [0, 0]


def test_newcomer_gets_the_mean_share() -> None:
    assert proportional_split(90, [60.0, 0.0, 30.0]) == [40, 30, 20]
    assert proportional_split(9, [0.0, math.nan]) == [5, 4]
    with pytest.raises(ValueError):
        proportional_split(5, [])


@fuzz_settings(300)
@given(n=st.integers(0, 10**6), speeds=st.lists(
    st.one_of(st.floats(0, 1e6), st.just(math.nan)), min_size=1, max_size=8))
def test_split_is_a_partition_close_to_proportional(n, speeds) -> None:
    sizes = proportional_split(n, speeds)
    assert sum(sizes) == n and all(s >= 0 for s in sizes) and len(sizes) == len(speeds)
    known = [s for s in speeds if s > 0 and math.isfinite(s)]
    mean = sum(known) / len(known) if known else 1.0
    weights = [s if s > 0 and math.isfinite(s) else mean for s in speeds]
    for size, w in zip(sizes, weights):
        assert abs(size - n * w / sum(weights)) < 1.0


def test_speed_estimate_smooths_and_predicts() -> None:
    speed = SpeedEstimate()
    assert speed.expected_seconds(10) is None
    speed.update(100, 1.0)
    assert speed.expected_seconds(50) == pytest.approx(0.5)
    speed.update(300, 1.0)
    assert speed.designs_per_s == pytest.approx(200.0)
    speed.update(0, 0.0)  # an empty answer says nothing about speed
    assert speed.designs_per_s == pytest.approx(200.0)
