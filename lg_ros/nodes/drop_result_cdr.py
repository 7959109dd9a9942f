"""The DropResults of a whole evaluate request, serialised to CDR without message objects.

An evaluate request answers hundreds of designs, and each is published as a DropResult.
Building an rclpy message and serialising it costs about 45 us a design, a tenth of the
drop itself; packing the same bytes with `struct` costs about 3 us. The layout is
DropResult's (msg_defs/msg/DropResult.msg) in little-endian plain CDR, as rmw writes it:
a 4-byte encapsulation header, then each field aligned to its size from the payload's
start, strings as a uint32 length (with the NUL) and their bytes; padding is zero.
tests/ros/test_drop_result_cdr.py decodes it with rclpy and with rosbags.
"""
from __future__ import annotations

import math
import struct
from collections.abc import Mapping, Sequence
from functools import lru_cache

import numpy as np

from lg_ros.model import METRIC_NAMES
from lg_ros.nodes.conversions import CONDITION_NAMES
from lg_ros.nodes.timeline import NS

ENCAPSULATION = b'\x00\x01\x00\x00'   # CDR, little endian


def _string(length: int) -> list[tuple[int, str, int]]:
    """A string of `length` bytes: its uint32 length (with the NUL), then the bytes."""
    return [(4, 'I', 4), (1, f'{length + 1}s', length + 1)]


@lru_cache(maxsize=64)
def _layout(frame_id: int, model: int, tire_model: int, error: int) -> struct.Struct:
    """The struct of one DropResult whose strings have these byte lengths (without NUL)."""
    doubles = 4 + 4 + len(METRIC_NAMES)                  # design, objectives, metrics
    fields = [(4, 'i', 4), (4, 'I', 4), *_string(frame_id),   # header: stamp, frame_id
              (4, 'I', 4), *_string(model), *_string(tire_model),   # drop_id, ...
              (8, f'{doubles}d', 8 * doubles), (1, '??', 2),   # ..., ok, bottomed
              *_string(error), (8, f'{len(CONDITION_NAMES)}d', 8 * len(CONDITION_NAMES))]
    fmt, offset = '<', 0                                 # (alignment, code, size)
    for align, code, size in fields:
        pad = -offset % align
        fmt, offset = fmt + 'x' * pad + code, offset + pad + size
    return struct.Struct(fmt)


def drop_results_cdr(*, drop_ids: Sequence[int], stamp_ns: int, model: str, tire_model: str,
                     designs: np.ndarray, objectives: np.ndarray,
                     metrics: Mapping[str, np.ndarray], ok: Sequence[bool],
                     bottomed: Sequence[bool], errors: Sequence[str],
                     condition: Mapping[str, float] | None = None,
                     frame_id: str = '') -> list[bytes]:
    """One serialised DropResult per row, the same as `conversions.drop_result_msg` would
    give for each; metrics missing from `metrics` and a missing condition are NaN."""
    n = len(drop_ids)
    sec, nanosec = divmod(int(stamp_ns), NS)
    strings = [s.encode() for s in (frame_id, model, tire_model)]
    lengths = tuple(len(s) for s in strings)
    nan = np.full(n, math.nan)
    doubles = np.column_stack([np.asarray(designs, float).reshape(n, 4),
                               np.asarray(objectives, float).reshape(n, 4),
                               *[np.asarray(metrics.get(k, nan), float) for k in METRIC_NAMES]])
    rows = doubles.tolist()
    tail = [float((condition or {}).get(k, math.nan)) for k in CONDITION_NAMES]
    frame, model_b, tire_b = strings
    out = []
    for i in range(n):
        error = errors[i].encode()
        layout = _layout(*lengths, len(error))
        out.append(ENCAPSULATION + layout.pack(
            sec, nanosec, lengths[0] + 1, frame, int(drop_ids[i]), lengths[1] + 1, model_b,
            lengths[2] + 1, tire_b, *rows[i], bool(ok[i]), bool(bottomed[i]),
            len(error) + 1, error, *tail))
    return out
