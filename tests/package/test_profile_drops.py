"""bench/profile_drops.py's reading of perf: numba's mangled names, and the shares summed
per function from perf report's lines."""
from __future__ import annotations

import pytest

from support import bench_script


@pytest.fixture(scope='module')
def profile_drops():
    return bench_script('profile_drops')


def test_numba_names_are_unmangled_to_the_python_path(profile_drops):
    mangled = ('_ZN6lg_ros5model5bathe6_solveB4v102B94c8tJTIeFIjxB2IKSgI4CrvQCk0Z4yRYcWsC'
               'AgXrKFt1X1epFwMRTnJ_2bsrqOgnpyfV1KUmFyiXqsJDOciiHmaAA_3d_3dE8UniTupleIdLi4EEdd')
    assert profile_drops.numba_name(mangled) == 'lg_ros.model.bathe._solve'
    assert profile_drops.numba_name('_ZN6lg_ros5model10integrator10_integrateB3v14E') == \
        'lg_ros.model.integrator._integrate'
    assert profile_drops.numba_name('__ieee754_log_fma') == '__ieee754_log_fma'


def test_shares_sum_the_versions_of_one_function(profile_drops):
    report = '\n'.join([
        '# Samples: 24K of event cpu-clock',
        '    22.98%  [.] _ZN6lg_ros5model5bathe6_solveB4v102B94abcE8UniTupleIdLi4EE',
        '     1.02%  [.] _ZN6lg_ros5model5bathe6_solveB4v300B94defE8UniTupleIdLi4EE',
        '     4.59%  [.] __ieee754_log_fma',
        '     0.60%  [k] irqentry_exit',
        '',
    ])
    listed = profile_drops.shares(report)
    assert [name for _, name in listed] == ['lg_ros.model.bathe._solve', '__ieee754_log_fma',
                                            'irqentry_exit']
    assert [share for share, _ in listed] == pytest.approx([24.0, 4.59, 0.6])
