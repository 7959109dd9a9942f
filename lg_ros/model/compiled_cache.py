"""Keep numba's on-disk cache of the compiled drop core consistent with its sources.

numba checks a cached function against its own source file only. A compiled function
carries the code of the functions it calls, so after a change to `bathe.advance` the cached
`events.locate_switch` (whose file did not change) still runs the old `advance`: the drop
then mixes two integrators, and its objectives differ from a fresh build's. Here the cache
is stamped with a digest of every source of this package and dropped whole when it no longer
matches, so the next call compiles everything again.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
STAMP_NAME = 'compiled-sources.sha256'


def sources_digest(package_dir: Path = PACKAGE_DIR) -> str:
    """SHA-256 over the package's .py files, in name order."""
    digest = hashlib.sha256()
    for path in sorted(package_dir.glob('*.py')):
        digest.update(path.name.encode() + b'\0' + path.read_bytes() + b'\0')
    return digest.hexdigest()


def drop_stale_cache(package_dir: Path = PACKAGE_DIR) -> bool:
    """Remove the package's numba cache files unless its stamp matches the sources; return
    True when they were removed. Nothing is done under NUMBA_CACHE_DIR (a cache elsewhere is
    its owner's to manage) or where the cache directory cannot be written."""
    if os.environ.get('NUMBA_CACHE_DIR'):
        return False
    cache = package_dir / '__pycache__'
    stamp = cache / STAMP_NAME
    digest = sources_digest(package_dir)
    try:
        if stamp.read_text() == digest:
            return False
    except OSError:
        pass
    try:
        cache.mkdir(exist_ok=True)
        for path in [*cache.glob('*.nbi'), *cache.glob('*.nbc')]:
            path.unlink(missing_ok=True)   # another process may be clearing it too
        # Written aside and renamed, so a process starting meanwhile never reads half a stamp.
        fresh = stamp.with_name(f'{STAMP_NAME}.{os.getpid()}')
        fresh.write_text(digest)
        os.replace(fresh, stamp)
    except OSError:
        return False
    return True
