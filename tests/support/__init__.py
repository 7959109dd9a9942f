"""Helpers shared by the tests: imported as `support.<module>`.

pytest puts `tests/` on sys.path (`pythonpath` in setup.cfg's [tool:pytest]); a child
process that imports these helpers gets the same entry from `child_pythonpath()`.
"""
from __future__ import annotations

import os
from pathlib import Path

TESTS = Path(__file__).resolve().parents[1]
REPO = TESTS.parent


def child_pythonpath(base: str | None = None) -> str:
    """PYTHONPATH for a child process: the source tree, then tests/ (for `support.*`)."""
    return os.pathsep.join(filter(None, [str(REPO), str(TESTS), base]))


def bench_script(name: str):
    """bench/<name>.py imported as a module (bench/ is not a package)."""
    import importlib.util
    spec = importlib.util.spec_from_file_location(name, REPO / 'bench' / f'{name}.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
