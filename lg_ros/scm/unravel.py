"""Hsu's unravelling algorithm for a simple cell map (MODEL.md §10).

Every sequence z -> C(z) -> C(C(z)) -> ... started from an unprocessed cell ends in one of
three ways: it leaves the studied cells (the sink), it closes a loop within itself (a new
periodic group), or it runs into a cell processed earlier (it joins that cell's group).
Each cell gets Hsu's three numbers: group, step (steps to reach the group's cycle, or to
leave for sink cells; 0 on the cycle) and period.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lg_ros.scm.cells import SINK

SINK_KIND, TRANSIENT, PERIODIC = 0, 1, 2
KIND_NAMES = {SINK_KIND: 'sink', TRANSIENT: 'transient', PERIODIC: 'periodic'}


@dataclass(frozen=True)
class Unravelled:
    """Hsu's numbers of each studied cell (arrays aligned with `cells`)."""

    cells: np.ndarray   # linear indices, sorted
    image: np.ndarray   # C(z); SINK, or a cell that may lie outside `cells` (also sink)
    group: np.ndarray   # 0 = sink group, 1.. = periodic groups in order of discovery
    step: np.ndarray    # steps to the cycle (0 = periodic) or, for sink cells, to leaving
    period: np.ndarray  # period of the group's cycle; 0 for the sink group

    @property
    def kind(self) -> np.ndarray:
        """SINK_KIND, TRANSIENT or PERIODIC per cell."""
        return np.where(self.group == 0, SINK_KIND, np.where(self.step == 0, PERIODIC, TRANSIENT))

    @property
    def periodic(self) -> np.ndarray:
        """The periodic cells (Pareto candidates at this resolution), sorted."""
        return self.cells[self.kind == PERIODIC]

    @property
    def n_groups(self) -> int:
        return int(self.group.max(initial=0))


def unravel(cells: np.ndarray, image: np.ndarray) -> Unravelled:
    """Classify the cells of a map C given as `image[i] = C(cells[i])`.

    `cells` must be sorted and unique. Images equal to SINK or not in `cells` leave the
    studied set and count as the sink.
    """
    cells = np.asarray(cells, dtype=np.int64)
    image = np.asarray(image, dtype=np.int64)
    if cells.shape != image.shape or cells.ndim != 1:
        raise ValueError('cells and image must be 1-D arrays of the same length')
    if cells.size and np.any(np.diff(cells) <= 0):
        raise ValueError('cells must be sorted and unique')
    pos = np.searchsorted(cells, image)
    pos = np.minimum(pos, max(cells.size - 1, 0))
    succ = np.where((image != SINK) & (cells.size > 0) & (cells[pos] == image), pos, -1)
    succ = succ.tolist()

    n = cells.size
    group = [-2] * n          # -2 unprocessed, -1 on the sequence being built
    step = [0] * n
    period = [0] * n
    seq_pos: dict[int, int] = {}
    n_groups = 0
    for start in range(n):
        if group[start] != -2:
            continue
        seq: list[int] = []
        seq_pos.clear()
        cur = start
        while True:
            if cur < 0:                        # left the studied cells: sink sequence
                g, base, per = 0, 0, 0
                cycle_at = len(seq)
                break
            if group[cur] == -2:
                group[cur] = -1
                seq_pos[cur] = len(seq)
                seq.append(cur)
                cur = succ[cur]
                continue
            if group[cur] == -1:               # closed a loop within this sequence
                n_groups += 1
                g, base = n_groups, 0
                cycle_at = seq_pos[cur]
                per = len(seq) - cycle_at
                break
            g, base, per = group[cur], step[cur], period[cur]   # joined an earlier group
            cycle_at = len(seq)
            break
        for i, c in enumerate(seq):
            group[c] = g
            period[c] = per
            if i >= cycle_at and g > 0 and base == 0 and cycle_at < len(seq):
                step[c] = 0                     # on the new cycle
            else:
                step[c] = base + (cycle_at - i) if g > 0 else (len(seq) - i) + base
    return Unravelled(cells=cells, image=image, group=np.array(group, dtype=np.int64),
                      step=np.array(step, dtype=np.int64),
                      period=np.array(period, dtype=np.int64))
