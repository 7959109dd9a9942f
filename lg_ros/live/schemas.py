"""ros2msg schema text (the concatenated definition Foxglove and MCAP expect) for a type."""
from __future__ import annotations

import os
import sys
from functools import lru_cache
from pathlib import Path

from lg_ros.errors import LgError

_SOURCE_MSGS = Path(__file__).resolve().parents[2] / 'msg_defs' / 'msg'


def _lg_interfaces_msg_dir() -> Path:
    """Installed lg_interfaces/msg (ament prefixes, then this interpreter's), else msg_defs/."""
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    for prefix in [*prefixes, sys.prefix]:
        candidate = Path(prefix) / 'share' / 'lg_interfaces' / 'msg'
        if candidate.is_dir():
            return candidate
    if _SOURCE_MSGS.is_dir():
        return _SOURCE_MSGS
    raise LgError('lg_interfaces message definitions not found (is lg_interfaces installed?)')


@lru_cache(maxsize=1)
def _typestore():
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_KILTED)
    types = {}
    for path in sorted(_lg_interfaces_msg_dir().glob('*.msg')):
        types.update(get_types_from_msg(path.read_text(), f'lg_interfaces/msg/{path.stem}'))
    store.register(types)
    return store


def ros2msg_schema(msgtype: str) -> str:
    """Full definition of `msgtype` ('pkg/msg/Name') with every nested type appended."""
    store = _typestore()
    if msgtype not in store.fielddefs:
        raise LgError(f'unknown message type {msgtype!r}')
    text, _ = store.generate_msgdef(msgtype, ros_version=2)
    return text
