"""The rosbags typestore a recorder needs: Kilted's standard types plus installed packages'.

A bag must carry the full definition of every type it holds, so that rosbags, `mcap` and
Foxglove decode it without lg_interfaces installed. Types missing from rosbags' Kilted
store (lg_interfaces and any other package) are parsed from the `.msg` files the package
installs into its ament share directory.
"""
from __future__ import annotations

import importlib
from pathlib import Path

from rosbags.typesys import Stores, get_typestore, get_types_from_msg
from rosbags.typesys.store import Typestore

_STAMP_TYPES = {'std_msgs/msg/Header', 'builtin_interfaces/msg/Time'}


class UnknownTypeError(LookupError):
    """A message type with no definition in the typestore or any package share directory."""


def kilted_typestore() -> Typestore:
    return get_typestore(Stores.ROS2_KILTED)


def ensure_type(store: Typestore, msgtype: str) -> None:
    """Register `msgtype` ('pkg/msg/Name') and its package's messages if the store lacks it."""
    if msgtype in store.fielddefs:
        return
    package = msgtype.split('/', 1)[0]
    msg_dir = _share_msg_dir(package)
    if msg_dir is None or not (msg_dir / f'{msgtype.rsplit("/", 1)[-1]}.msg').is_file():
        raise UnknownTypeError(f'no message definition found for {msgtype}')
    types: dict = {}
    for path in sorted(msg_dir.glob('*.msg')):
        types.update(get_types_from_msg(path.read_text(encoding='utf-8'),
                                        f'{package}/msg/{path.stem}'))
    store.register(types)


def has_leading_stamp(store: Typestore, msgtype: str) -> bool:
    """True when the message starts with a std_msgs/Header or a Time (e.g. Clock).

    Its CDR then begins, after the 4-byte encapsulation header, with int32 sec and
    uint32 nanosec, which the recorder uses as the log time.
    """
    _, fields = store.fielddefs[msgtype]
    if not fields:
        return False
    _, (_, name) = fields[0]
    return isinstance(name, str) and name in _STAMP_TYPES


def message_class(msgtype: str) -> type:
    """The generated rclpy message class of 'pkg/msg/Name'."""
    package, kind, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{package}.{kind}'), name)


def _share_msg_dir(package: str) -> Path | None:
    try:
        from ament_index_python.packages import (PackageNotFoundError,
                                                 get_package_share_directory)
        try:
            return Path(get_package_share_directory(package)) / 'msg'
        except PackageNotFoundError:
            return None
    except ImportError:
        return None
