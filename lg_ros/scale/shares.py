"""How a batch is split across simulators: in proportion to how fast each one answers."""
from __future__ import annotations

import math
from dataclasses import dataclass


def proportional_split(n: int, speeds: list[float]) -> list[int]:
    """Sizes summing to n, proportional to speeds (largest-remainder rounding).

    A simulator with no estimate yet (speed <= 0 or NaN) gets the mean of the others, or an
    equal share when none has one: a newcomer is tried, not starved.
    """
    if not speeds:
        raise ValueError('no simulator to split the batch across')
    known = [s for s in speeds if s > 0 and math.isfinite(s)]
    default = sum(known) / len(known) if known else 1.0
    weights = [s if s > 0 and math.isfinite(s) else default for s in speeds]
    total = sum(weights)
    exact = [n * w / total for w in weights]
    sizes = [math.floor(e) for e in exact]
    by_remainder = sorted(range(len(speeds)), key=lambda i: (sizes[i] - exact[i], i))
    for i in by_remainder[:n - sum(sizes)]:
        sizes[i] += 1
    return sizes


@dataclass
class SpeedEstimate:
    """Designs per second of one simulator, smoothed over its recent answers."""

    designs_per_s: float = 0.0   # 0 until the first answer
    smoothing: float = 0.5       # weight of the newest measurement

    def update(self, designs: int, seconds: float) -> None:
        if designs <= 0 or seconds <= 0:
            return
        measured = designs / seconds
        if self.designs_per_s <= 0:
            self.designs_per_s = measured
        else:
            self.designs_per_s += self.smoothing * (measured - self.designs_per_s)

    def expected_seconds(self, designs: int) -> float | None:
        """How long `designs` should take, or None before the first answer."""
        return designs / self.designs_per_s if self.designs_per_s > 0 else None
