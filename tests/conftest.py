"""The whole suite's hooks: how pytest-xdist shares the tests out, and the tallies that
pytest's terminal summary prints (fuzz cases tried, the accuracy test's worst errors).

`make test` runs the suite in two parts: every test but the `serial` ones on two workers
(`pytest -n 2 --dist loadfile --no-loadscope-reorder -m 'not serial'`), then the `serial`
ones alone, because they assert wall times, heartbeats or hang detection that a test
beside them would skew. A worker takes a whole file at a time, so a file's module fixtures
are built once (a session fixture, such as tests/ros's `pipeline_run`, once per worker
that needs it). Files marked `heavy` (half a minute or more) are handed out first.
"""
from __future__ import annotations

import pytest

from support import accuracy_report
from support.fuzzing import FUZZ_CASES

# accuracy metrics whose error is in seconds; the others are relative
ABSOLUTE = ('settling_time', 'lift_zero_time', 'lift_return_time', 'lift_zero_time_2')


def pytest_collection_modifyitems(items) -> None:
    """The files holding a `heavy` test first: the workers then end together rather than
    one of them finishing a long file alone (`--no-loadscope-reorder` keeps this order)."""
    heavy = {item.path for item in items if item.get_closest_marker('heavy') is not None}
    items.sort(key=lambda item: item.path not in heavy)


def pytest_sessionfinish(session) -> None:
    workeroutput = getattr(session.config, 'workeroutput', None)
    if workeroutput is not None:   # an xdist worker: its tallies go to the controller
        # (execnet sends builtin types only: no numpy scalars)
        workeroutput['fuzz_cases'] = dict(FUZZ_CASES)
        workeroutput['accuracy_worst'] = {metric: (float(error), case) for metric, (error, case)
                                          in accuracy_report.WORST.items()}


@pytest.hookimpl(optionalhook=True)
def pytest_testnodedown(node, error) -> None:
    output = getattr(node, 'workeroutput', {})
    FUZZ_CASES.update(output.get('fuzz_cases', {}))
    for metric, (worst, case) in output.get('accuracy_worst', {}).items():
        accuracy_report.record(metric, worst, case)


def pytest_terminal_summary(terminalreporter) -> None:
    if FUZZ_CASES:
        terminalreporter.section('fuzz cases tried')
        for name, count in sorted(FUZZ_CASES.items()):
            terminalreporter.write_line(f'{name}: {count}')
        terminalreporter.write_line(f'total: {sum(FUZZ_CASES.values())}')
    if accuracy_report.WORST:
        terminalreporter.section('drop accuracy vs Radau reference (worst case per metric)')
        for metric, (error, case) in sorted(accuracy_report.WORST.items()):
            unit = ' s' if metric in ABSOLUTE else ' (relative)'
            terminalreporter.write_line(f'{metric:<16} {error:.2e}{unit}  at {case}')
