"""The numba cache of the drop core is dropped whole when any of its sources changes."""
import os
from pathlib import Path

import pytest

from lg_ros.model import compiled_cache
from lg_ros.model.compiled_cache import STAMP_NAME, drop_stale_cache, sources_digest


@pytest.fixture
def package(tmp_path, monkeypatch) -> Path:
    monkeypatch.delenv('NUMBA_CACHE_DIR', raising=False)
    (tmp_path / 'bathe.py').write_text('def advance(): return 1\n')
    (tmp_path / 'events.py').write_text('def locate_switch(): return 2\n')
    cache = tmp_path / '__pycache__'
    cache.mkdir()
    for name in ('events.locate_switch-165.py311.nbi', 'events.locate_switch-165.py311.1.nbc',
                 'events.cpython-311.pyc'):
        (cache / name).write_bytes(b'compiled')
    return tmp_path


def _cached(package: Path) -> set[str]:
    return {p.name for p in (package / '__pycache__').iterdir()}


def test_an_unstamped_cache_is_dropped_and_stamped(package):
    assert drop_stale_cache(package)
    assert _cached(package) == {'events.cpython-311.pyc', STAMP_NAME}
    assert (package / '__pycache__' / STAMP_NAME).read_text() == sources_digest(package)


def test_a_matching_stamp_keeps_what_was_compiled_since(package):
    drop_stale_cache(package)
    (package / '__pycache__' / 'bathe.advance-10.py311.nbi').write_bytes(b'fresh')
    assert not drop_stale_cache(package)
    assert 'bathe.advance-10.py311.nbi' in _cached(package)


def test_a_change_to_one_source_drops_the_callers_cache_in_other_files(package):
    drop_stale_cache(package)
    (package / '__pycache__' / 'events.locate_switch-165.py311.nbi').write_bytes(b'old advance')
    (package / 'bathe.py').write_text('def advance(): return 3\n')
    assert drop_stale_cache(package)
    assert 'events.locate_switch-165.py311.nbi' not in _cached(package)


def test_a_cache_elsewhere_is_left_alone(package, monkeypatch):
    monkeypatch.setenv('NUMBA_CACHE_DIR', str(package / 'elsewhere'))
    assert not drop_stale_cache(package)
    assert 'events.locate_switch-165.py311.nbi' in _cached(package)


@pytest.mark.skipif(bool(os.environ.get('NUMBA_CACHE_DIR')), reason='the cache is elsewhere')
def test_importing_the_model_stamps_its_own_cache():
    stamp = compiled_cache.PACKAGE_DIR / '__pycache__' / STAMP_NAME
    assert stamp.read_text() == sources_digest()
