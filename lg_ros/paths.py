"""Where lg_ros finds its installed data (config/, launch/) and writes its output (bags/)."""
from __future__ import annotations

import os
import sys
from pathlib import Path

PACKAGE = 'lg_ros'
_SOURCE_ROOT = Path(__file__).resolve().parents[1]


def ensure_ament_prefix() -> None:
    """Default AMENT_PREFIX_PATH to this interpreter's prefix, where the ROS wheels live."""
    os.environ.setdefault('AMENT_PREFIX_PATH', sys.prefix)


def share_dir() -> Path:
    """The package's share directory: the ament index, else the source checkout."""
    ensure_ament_prefix()
    try:
        from ament_index_python.packages import get_package_share_directory
        share = Path(get_package_share_directory(PACKAGE))
        if (share / 'config').is_dir():
            return share
    except Exception:  # no ament index (plain pip install, or a source checkout)
        pass
    return _SOURCE_ROOT


def config_path(name: str) -> Path:
    """Path of a packaged config file, e.g. config_path('gear.yaml')."""
    return share_dir() / 'config' / name
