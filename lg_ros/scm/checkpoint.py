"""Checkpoint files of an SCM run: the evaluation cache, appended batch by batch.

The optimiser is a deterministic sequence of batches, so the cache is the whole state: a
resumed run replays the sequence and every design already in the cache is free.

The file is a header (format, fingerprint, design and objective counts) and then one
record per evaluated batch: its rows, the level it ran in, and a CRC-32 of them. Each batch
appends only its own rows, so a run's checkpoint costs O(designs) to write, not a rewrite of
the whole cache after every batch (311 rewrites, about 1 GB, at the paper's resolution).
The header and the first record are written to a temporary name and renamed, so the file
appears with a whole batch in it. A run killed while appending leaves a torn last record:
reading stops at it, so only that batch, the one in flight, is evaluated again, and the
next append cuts it off.
"""
from __future__ import annotations

import hashlib
import json
import os
import struct
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lg_ros.errors import ConfigError

FORMAT = 2
_MAGIC = b'LGSCMCK\x00'
_HEADER = struct.Struct('<8sIII64s')     # magic, format, dim, objectives, fingerprint
_RECORD = struct.Struct('<4sIQI')        # tag, level, rows, CRC-32 of the payload
_TAG = b'BTCH'


def fingerprint(problem, **settings) -> str:
    """Hash of everything that changes the run's answers: settings, bounds, problem id."""
    doc = {
        'format': FORMAT,
        'problem': f'{type(problem).__module__}.{type(problem).__qualname__}',
        'problem_fingerprint': str(getattr(problem, 'fingerprint', '')),
        'lower': [float(v).hex() for v in np.asarray(problem.lower, float).ravel()],
        'upper': [float(v).hex() for v in np.asarray(problem.upper, float).ravel()],
        'settings': {k: (list(v) if isinstance(v, tuple) else v) for k, v in settings.items()},
    }
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()


@dataclass
class Contents:
    """What a checkpoint file holds: its fingerprint, the rows of its whole records in
    evaluation order, the level of the last one, and where the whole records end."""
    fingerprint: str
    X: np.ndarray
    F: np.ndarray
    ok: np.ndarray
    level: int
    end: int


def read(path: str | os.PathLike) -> Contents:
    """The whole records of a checkpoint file; a torn or corrupt tail is left out."""
    path = Path(path)
    try:
        data = path.read_bytes()
        magic, fmt, dim, m, key = _HEADER.unpack_from(data, 0)
    except (OSError, struct.error) as exc:
        raise ConfigError(f'checkpoint {path} is not a readable SCM checkpoint ({exc})') from exc
    if magic != _MAGIC or fmt != FORMAT or dim < 1:
        raise ConfigError(f'checkpoint {path} is not a readable SCM checkpoint (format '
                          f'{fmt if magic == _MAGIC else "unknown"}, this version reads '
                          f'{FORMAT})')
    row_bytes = 8 * (dim + m) + 1
    pos, level, parts = _HEADER.size, 0, []
    while pos + _RECORD.size <= len(data):
        tag, rec_level, rows, crc = _RECORD.unpack_from(data, pos)
        start, stop = pos + _RECORD.size, pos + _RECORD.size + rows * row_bytes
        if tag != _TAG or stop > len(data) or zlib.crc32(data[start:stop]) != crc:
            break
        x_end, f_end = start + 8 * dim * rows, start + 8 * (dim + m) * rows
        parts.append((np.frombuffer(data, '<f8', dim * rows, start).reshape(rows, dim),
                      np.frombuffer(data, '<f8', m * rows, x_end).reshape(rows, m),
                      np.frombuffer(data, np.uint8, rows, f_end).astype(bool)))
        pos, level = stop, rec_level
    if parts:
        X, F, ok = (np.concatenate(column) for column in zip(*parts))
    else:
        X, F, ok = np.zeros((0, dim)), np.zeros((0, m)), np.zeros(0, bool)
    return Contents(key.decode('ascii', 'replace'), X, F, ok, level, pos)


class Checkpoint:
    """The checkpoint file of one run (fingerprint `key`): `load` what an earlier run
    wrote, then `append` every batch this one evaluates."""

    def __init__(self, path: str | os.PathLike, key: str) -> None:
        self.path = Path(path)
        self.key = key
        self._end: int | None = None   # where appending continues; None: no file yet

    def load(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """Cached (X, F, ok) of the file, if it was written with the same fingerprint;
        None if there is no file."""
        if not self.path.exists():
            return None
        contents = read(self.path)
        if contents.fingerprint != self.key:
            raise ConfigError(f'checkpoint {self.path} was written by a run with different '
                              'settings or problem; delete it or pass another --checkpoint '
                              'path')
        self._end = contents.end
        return contents.X, contents.F, contents.ok

    def append(self, X: np.ndarray, F: np.ndarray, ok: np.ndarray, level: int) -> None:
        """Add one evaluated batch (its rows only)."""
        X = np.ascontiguousarray(X, '<f8')
        F = np.ascontiguousarray(F, '<f8')
        payload = X.tobytes() + F.tobytes() + np.asarray(ok, np.uint8).tobytes()
        record = _RECORD.pack(_TAG, int(level), len(X), zlib.crc32(payload)) + payload
        if self._end is None:
            header = _HEADER.pack(_MAGIC, FORMAT, X.shape[1], F.shape[1],
                                  self.key.encode('ascii'))
            tmp = self.path.with_name(self.path.name + '.tmp')
            tmp.write_bytes(header + record)
            os.replace(tmp, self.path)
            self._end = len(header) + len(record)
            return
        with open(self.path, 'r+b') as fh:
            fh.truncate(self._end)      # a torn record of a killed run goes
            fh.seek(self._end)
            fh.write(record)
        self._end += len(record)
