"""Many messages of one type serialised to CDR at once, as rows of a numpy record array.

A published drop is about 25 000 messages. rclpy converts and serialises each one in about
40 us, which made publishing a drop take longer than simulating a thousand. Messages of one
type whose strings are the same have one byte layout, so here they are one structured
array in the type's little-endian plain CDR (as rmw writes it): the 4-byte encapsulation
header, then each field aligned to its size from the payload's start, a string as a uint32
length (with the NUL) and its bytes, padding zero. The layout comes from the typestore's
definition of the type, so it cannot drift from the .msg files. Columns are filled with
numpy, and each row is one message's bytes: about 1 us a message.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from functools import lru_cache

import numpy as np
from rosbags.interfaces import Nodetype

from lg_ros.bagtools.typestore import bag_typestore, ensure_type
from lg_ros.errors import LgError

ENCAPSULATION = b'\x00\x01\x00\x00'   # CDR, little endian
_HEADER = len(ENCAPSULATION)
_LENGTH = '#length'
_ENCAPSULATION_FIELD = '#encapsulation'   # '#' cannot start a field name of a message
_PRIMITIVES = {'bool': '?', 'byte': 'u1', 'char': 'u1', 'octet': 'u1', 'int8': 'i1',
               'uint8': 'u1', 'int16': '<i2', 'uint16': '<u2', 'int32': '<i4',
               'uint32': '<u4', 'int64': '<i8', 'uint64': '<u8', 'float32': '<f4',
               'float64': '<f8', 'float': '<f4', 'double': '<f8'}


class UnsupportedLayoutError(LgError, TypeError):
    """A type whose rows cannot share one layout (it has a sequence or a wide string)."""


def length_field(path: str) -> str:
    """The record field holding the CDR length (with the NUL) of the string at `path`."""
    return f'{path}{_LENGTH}'


@lru_cache(maxsize=64)
def record_dtype(msgtype: str, strings: tuple[tuple[str, int], ...] = ()) -> np.dtype:
    """The CDR layout of `msgtype` as a numpy dtype, the encapsulation header included.

    Fields are named by their path ('header.stamp.sec'; a string: its bytes under its path
    and its length under `length_field(path)`). `strings`: (path, byte length without the
    NUL) of every string field; a string not given is empty.
    """
    store = bag_typestore()
    ensure_type(store, msgtype)
    lengths = dict(strings)
    names, formats, offsets = [_ENCAPSULATION_FIELD], ['S4'], [0]
    end = _HEADER

    def add(name: str, fmt, size: int, align: int) -> None:
        nonlocal end
        start = end + (-(end - _HEADER) % align)
        names.append(name)
        formats.append(fmt)
        offsets.append(start)
        end = start + size

    def walk(typename: str, prefix: str) -> None:
        for field, (kind, detail) in store.fielddefs[typename][1]:
            path = f'{prefix}{field}'
            if kind == Nodetype.NAME:
                walk(detail, f'{path}.')
            elif kind == Nodetype.BASE and detail[0] == 'string':
                add(length_field(path), '<u4', 4, 4)
                size = lengths.pop(path, 0) + 1
                add(path, f'S{size}', size, 1)
            elif kind == Nodetype.BASE and detail[0] in _PRIMITIVES:
                fmt = np.dtype(_PRIMITIVES[detail[0]])
                add(path, fmt, fmt.itemsize, fmt.itemsize)
            elif (kind == Nodetype.ARRAY and detail[0][0] == Nodetype.BASE
                  and detail[0][1][0] in _PRIMITIVES):
                fmt = np.dtype(_PRIMITIVES[detail[0][1][0]])
                add(path, (fmt, (detail[1],)), fmt.itemsize * detail[1], fmt.itemsize)
            else:
                raise UnsupportedLayoutError(
                    f'{typename}.{field}: only primitives, strings, nested messages and '
                    'fixed arrays of primitives have one layout for every row')

    walk(msgtype, '')
    if lengths:
        raise UnsupportedLayoutError(f'{msgtype} has no string field {", ".join(lengths)}')
    return np.dtype({'names': names, 'formats': formats, 'offsets': offsets,
                     'itemsize': end})


def serialise_rows(msgtype: str, n: int, values: Mapping[str, object],
                   strings: Mapping[str, str | Sequence[str]] | None = None) -> list[bytes]:
    """`n` serialised messages of `msgtype`, in row order.

    `values`: field path -> one value for every row, or one per row (a fixed array: shape
    (n, length)); fields not given are zero. `strings`: string field path -> one string,
    or one per row; rows are laid out in groups of equal strings.
    """
    constant = {p: s for p, s in (strings or {}).items() if isinstance(s, str)}
    varying = {p: list(s) for p, s in (strings or {}).items() if not isinstance(s, str)}
    if not varying:
        return _same_strings(msgtype, n, values, constant)
    groups: dict[tuple[str, ...], list[int]] = {}
    for i, key in enumerate(zip(*varying.values())):
        groups.setdefault(key, []).append(i)
    out = [b''] * n
    for key, members in groups.items():
        index = np.asarray(members)
        part = _same_strings(msgtype, index.size, {
            path: value if np.ndim(value) == 0 else np.asarray(value)[index]
            for path, value in values.items()}, {**constant, **dict(zip(varying, key))})
        for i, data in zip(members, part):
            out[i] = data
    return out


def _same_strings(msgtype: str, n: int, values: Mapping[str, object],
                  strings: Mapping[str, str]) -> list[bytes]:
    encoded = {path: text.encode() for path, text in strings.items()}
    dtype = record_dtype(msgtype, tuple(sorted((p, len(b)) for p, b in encoded.items())))
    rows = np.zeros(n, dtype=dtype)
    rows[_ENCAPSULATION_FIELD] = ENCAPSULATION
    for path in dtype.names:
        if path.endswith(_LENGTH):
            rows[path] = dtype[path[:-len(_LENGTH)]].itemsize
    for path, data in encoded.items():
        rows[path] = data
    for path, value in values.items():
        rows[path] = value
    data = rows.tobytes()
    size = dtype.itemsize
    return [data[i:i + size] for i in range(0, n * size, size)]
