"""The paper gear's answers, kept bit for bit: the 108 acceptance drops and the Pareto set of
`lg optimise --config config/scm.yaml`, as this machine's integrator gives them.

A change that must not move the paper gear (MODEL.md §12: its defaults give back §3
exactly) is checked against tests/model/data/paper_gear_golden.json. The drops are compiled
for the host CPU (FMA where it has it), so the bits are those of one CPU: the file records
its name and features, and a CPU that differs compares the drops to 1e-7 and leaves the
Pareto set (a cell on an edge may go the other way) unchecked. A change that is meant to
move the answers rewrites the file:

    .venv/bin/python -m support.paper_goldens     # from tests/, after reviewing the change
"""
from __future__ import annotations

import hashlib
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from support import REPO, child_pythonpath

GOLDEN = REPO / 'tests' / 'model' / 'data' / 'paper_gear_golden.json'
# the metrics of the paper (lg_ros.model METRIC_NAMES), each drop's row after F1..F4
METRICS = ('efficiency', 'final_displacement', 'max_stroke', 'peak_acceleration',
           'peak_strut_force', 'peak_tire_force', 'settling_time')


def cpu() -> str:
    """The CPU the drops are compiled for: LLVM's host name and features, as numba sees them."""
    import llvmlite.binding as ll
    return f'{ll.get_host_cpu_name()} {ll.get_host_cpu_features().flatten()}'


def acceptance_drops() -> dict[str, list[str]]:
    """F1..F4 and the paper's metrics of the 108 acceptance drops, as hex floats."""
    from lg_ros.model import MODELS, PAPER_TIRE_MODELS, evaluate_designs, load_gear_params
    from support.radau_reference import acceptance_designs
    out = {}
    for model in MODELS:
        for tire in PAPER_TIRE_MODELS:
            for name, params, design in acceptance_designs(load_gear_params()):
                ev = evaluate_designs(params, np.array([design]), model, tire)
                out[f'{name} {model} {tire}'] = (
                    [float(v).hex() for v in ev.objectives[0]]
                    + [float(ev.metrics[k][0]).hex() for k in METRICS])
    return out


def paper_pareto_set() -> dict[str, object]:
    """`lg optimise --config config/scm.yaml`, run as a user runs it: its pareto.csv's
    digest and its counts."""
    with tempfile.TemporaryDirectory() as out:
        code = 'import sys; from lg_ros.cli import main; sys.exit(main())'
        subprocess.run([sys.executable, '-c', code, 'optimise', '--config',
                        str(REPO / 'config' / 'scm.yaml'), '--out', out, '--no-progress'],
                       check=True, capture_output=True, cwd=out, timeout=1200,
                       env={'PYTHONPATH': child_pythonpath(), 'PATH': '/usr/bin:/bin',
                            'MPLBACKEND': 'Agg', 'HOME': out})
        summary = json.loads((Path(out) / 'summary.json').read_text())
        digest = hashlib.sha256((Path(out) / 'pareto.csv').read_bytes()).hexdigest()
    return {'pareto_csv_sha256': digest, 'pareto_points': summary['pareto_points'],
            'evaluations': summary['evaluations'], 'cache_hits': summary['cache_hits']}


def load() -> dict:
    return json.loads(GOLDEN.read_text())


if __name__ == '__main__':
    sys.path.insert(0, str(REPO))   # the source tree's lg_ros, which the Pareto half runs too
    GOLDEN.write_text(json.dumps({'cpu': cpu(), 'drops': acceptance_drops(),
                                  'pareto': paper_pareto_set()}, indent=1, sort_keys=True)
                      + '\n')
    print(f'wrote {GOLDEN}')
