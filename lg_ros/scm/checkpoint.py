"""Checkpoint files of an SCM run: the evaluation cache plus where the run was.

The optimiser is a deterministic sequence of batches, so the cache is the whole state: a
resumed run replays the sequence and every design already in the cache is free. The file
is written to a temporary name and renamed over the old one, so a run killed at any
moment leaves either the previous or the new checkpoint, never a torn one.
"""
from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np

from lg_ros.errors import ConfigError

FORMAT = 1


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


def save(path: str | os.PathLike, key: str, X: np.ndarray, F: np.ndarray, ok: np.ndarray,
         **meta: int) -> None:
    path = Path(path)
    tmp = path.with_name(path.name + '.tmp')
    with open(tmp, 'wb') as fh:
        np.savez(fh, fingerprint=np.array(key), X=X, F=F, ok=ok,
                 **{k: np.array(v) for k, v in meta.items()})
    os.replace(tmp, path)


def load(path: str | os.PathLike, key: str) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Cached (X, F, ok) of a checkpoint written with the same fingerprint; None if no file."""
    path = Path(path)
    if not path.exists():
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            stored = str(data['fingerprint'])
            X, F, ok = data['X'], data['F'], data['ok']
    except (OSError, KeyError, ValueError) as exc:
        raise ConfigError(f'checkpoint {path} is not a readable SCM checkpoint ({exc})') from exc
    if stored != key:
        raise ConfigError(f'checkpoint {path} was written by a run with different settings or '
                          'problem; delete it or pass another --checkpoint path')
    return X, F, ok
