"""The tqdm bar that `lg optimise` and `lg pipeline` show over an SCM run's levels: outside
lg_ros.cli, since the pipeline library (lg_ros.pipeline) draws it too."""
from __future__ import annotations

import sys


_STAGE_NAMES = {'polish': 'SCM polish', 'drops': 'publishing drops'}


class LevelProgressBar:
    """One bar per SCM level over its cells, then one per later stage (the polish, the
    published drops); a new level or stage closes the last bar."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self.bar = None
        self.level: int | str | None = None

    def show(self, level: int, levels: int, cells_done: int, cells_total: int,
             status: str, stage: str = 'map') -> None:
        """stage 'polish': the bar counts the polish's evaluations against its budget;
        'drops': the full drops published after the run."""
        if not self.enabled:
            return
        from tqdm import tqdm
        key = level if stage == 'map' else stage
        if self.bar is None or key != self.level:
            self.close()
            self.level = key
            # What was done before the bar appeared (the polish's cached drops, a resumed
            # run's cells) is its `initial`, so the rate counts only work done since.
            self.bar = tqdm(total=max(1, cells_total), initial=cells_done, file=sys.stderr,
                            dynamic_ncols=True,
                            unit='cell' if stage == 'map' else 'drop',
                            desc=_STAGE_NAMES.get(stage,
                                                  f'SCM level {level + 1}/{max(1, levels)}'))
        self.bar.total = max(self.bar.total, cells_total, cells_done)
        self.bar.n = cells_done
        self.bar.set_postfix_str(status, refresh=False)
        self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None
