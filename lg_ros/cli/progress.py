"""The tqdm bar that `lg optimise` and `lg pipeline` show over an SCM run's levels."""
from __future__ import annotations

import sys


class LevelProgressBar:
    """One bar per SCM level over its cells; a new level closes the last bar."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self.bar = None
        self.level: int | None = None

    def show(self, level: int, levels: int, cells_done: int, cells_total: int,
             status: str) -> None:
        if not self.enabled:
            return
        from tqdm import tqdm
        if self.bar is None or level != self.level:
            self.close()
            self.level = level
            self.bar = tqdm(total=max(1, cells_total), unit='cell', file=sys.stderr,
                            dynamic_ncols=True, desc=f'SCM level {level + 1}/{max(1, levels)}')
        self.bar.total = max(self.bar.total, cells_total, cells_done)
        self.bar.n = cells_done
        self.bar.set_postfix_str(status, refresh=False)
        self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None
