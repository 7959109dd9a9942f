"""Refuse to start recording where the bag could not be written: too little free space."""
from __future__ import annotations

import shutil
from pathlib import Path

from lg_ros.errors import ConfigError


def check_free_space(directory: Path, min_free_bytes: int) -> int:
    """Free bytes at `directory` (its nearest existing parent); ConfigError if below the floor."""
    probe = Path(directory).absolute()
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    free = shutil.disk_usage(probe).free
    if free < min_free_bytes:
        raise ConfigError(f'only {free / 2**20:.0f} MiB free at {probe}, below min_free_mb = '
                          f'{min_free_bytes / 2**20:.0f}; free some space or record elsewhere')
    return free
