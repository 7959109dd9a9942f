"""Which drops of a run are the baselines and the chosen optimum, and how they compare.

The run_config message names the drops (``drops: {conventional_baseline, improved_baseline,
knee}``); a bag without those keys is matched by design, model and tire law instead, so an
older or hand-made bag still reports.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lg_ros.errors import LgError
from lg_ros.report.bag import DropSummary, ParetoFront, RunBag

OBJECTIVES = ('F1', 'F2', 'F3', 'F4')
OBJECTIVE_LABELS = {
    'F1': r'F1 = $\int a^2\,dt$ [(m/s$^2$)$^2$ s]',
    'F2': r'F2 = $-\eta$ [-]',
    'F3': r'F3 = max|$\sigma_{avg,1}$| [Pa]',
    'F4': r'F4 = $t_b$ [s]',
}

# MODEL.md §11: the paper's changes, chosen optimum against baseline.
PAPER_CHANGES = {
    'peak_acceleration': -18.0, 'integral_a2': -6.0, 'efficiency': +10.0,
    'max_stroke': +19.0, 'peak_stress': -18.0, 'settling_time': +0.53,
}
# MODEL.md §11, Table 2: peak vertical ground force [N].
PAPER_TABLE2 = {'test': 22800.0, 'improved': 22014.0, 'conventional': 16699.0, 'ratio': 0.76}


@dataclass(frozen=True)
class Quantity:
    key: str
    label: str
    unit: str
    absolute_change: bool           # settling time: the paper gives a change in seconds


# The baseline-vs-optimum table in the paper's terms (peak |a|, ∫a², η, stroke, stress, t_b).
QUANTITIES = (
    Quantity('peak_acceleration', 'peak |a|', 'm/s^2', False),
    Quantity('integral_a2', '∫a² dt (F1)', '(m/s^2)^2*s', False),
    Quantity('efficiency', 'efficiency η', '-', False),
    Quantity('max_stroke', 'max stroke', 'm', False),
    Quantity('peak_stress', 'peak mean stress rod 1 (F3)', 'Pa', False),
    Quantity('settling_time', 'settling time t_b (F4)', 's', True),
)


def paper_terms(result: DropSummary) -> dict[str, float]:
    """One drop's values of QUANTITIES, from its DropResult."""
    return {
        'peak_acceleration': result.metrics['peak_acceleration'],
        'integral_a2': float(result.objectives[0]),
        'efficiency': result.metrics['efficiency'],
        'max_stroke': result.metrics['max_stroke'],
        'peak_stress': float(result.objectives[2]),
        'settling_time': result.metrics['settling_time'],
    }


def change(quantity: Quantity, base: float, new: float) -> float:
    """Change of the optimum against the baseline: in % or, for t_b, in seconds."""
    if quantity.absolute_change:
        return new - base
    return 100.0 * (new - base) / abs(base)


@dataclass
class Selection:
    """The drops the report plots and compares; None where the bag lacks them."""

    baseline_design: np.ndarray | None
    improved: DropSummary | None        # baseline, flexible + hybrid
    conventional: DropSummary | None    # baseline, two_mass + linear
    knee_indices: np.ndarray            # indices into the Pareto front
    knee_drops: dict[int, DropSummary]  # Pareto index -> its published drop
    chosen_index: int | None            # Pareto index of the chosen optimum
    chosen: DropSummary | None          # its published drop, else its evaluation
    choose_rule: str


def select(run: RunBag, choose: str = 'F1') -> Selection:
    config = run.run_config or {}
    named = config.get('drops') or {}
    baseline_design = _baseline_design(config, run)
    improved = _named_or_matched(run, named.get('improved_baseline'), baseline_design,
                                 'flexible', 'hybrid')
    conventional = _named_or_matched(run, named.get('conventional_baseline'),
                                     baseline_design, 'two_mass', 'linear')
    if baseline_design is None and improved is not None:
        baseline_design = improved.design
    pareto = run.pareto
    knee_indices = np.flatnonzero(pareto.knee) if pareto is not None else np.array([], int)
    knee_drops = _knee_drops(run, pareto, knee_indices, named.get('knee'))
    chosen_index = choose_knee(pareto, knee_indices, choose) if pareto is not None else None
    chosen = None
    if chosen_index is not None:
        chosen = knee_drops.get(chosen_index) or _find(
            run, pareto.designs[chosen_index], 'flexible', None, published=False)
    return Selection(baseline_design, improved, conventional, knee_indices, knee_drops,
                     chosen_index, chosen, choose)


def choose_knee(pareto: ParetoFront, knee_indices: np.ndarray, choose: str) -> int | None:
    """Pareto index of the chosen knee point: lowest F1..F4, or a given Pareto index."""
    if len(knee_indices) == 0:
        return None
    rule = choose.strip().upper()
    if rule in OBJECTIVES:
        column = pareto.objectives[knee_indices, OBJECTIVES.index(rule)]
        return int(knee_indices[int(np.argmin(column))])
    try:
        index = int(rule)
    except ValueError:
        raise LgError(f'--choose must be F1, F2, F3, F4 or a knee point index, not {choose!r}'
                      ) from None
    if index not in set(knee_indices.tolist()):
        raise LgError(f'--choose {index}: not a knee point; the knee points are Pareto indices '
                      f'{", ".join(map(str, knee_indices.tolist()))}')
    return index


def _baseline_design(config: dict, run: RunBag) -> np.ndarray | None:
    design = config.get('baseline_design')
    if design is None:
        gear = config.get('gear') or {}
        keys = ('P0', 'A0', 'k2', 'c2')
        if all(k in gear for k in keys):
            design = [gear[k] for k in keys]
    return None if design is None else np.asarray(design, dtype=float)


def _named_or_matched(run: RunBag, drop_id, design, model: str, tire: str):
    if drop_id is not None:
        return run.result(int(drop_id))
    if design is None:
        # No baseline design known: the only published drop of this model/tire pair.
        matches = [r for r in run.results if r.drop_id in run.series
                   and r.model == model and r.tire_model == tire]
        return matches[0] if len(matches) == 1 else None
    return _find(run, design, model, tire, published=True) or _find(
        run, design, model, tire, published=False)


def _find(run: RunBag, design, model: str, tire: str | None, *, published: bool):
    """The last DropResult of this design/model(/tire); published: only drops with series."""
    for result in reversed(run.results):
        if published and result.drop_id not in run.series:
            continue
        if (result.model == model and (tire is None or result.tire_model == tire)
                and np.allclose(result.design, design, rtol=1e-12, atol=0.0)):
            return result
    return None


def _knee_drops(run: RunBag, pareto, knee_indices, named) -> dict[int, DropSummary]:
    if pareto is None:
        return {}
    drops = {}
    if isinstance(named, dict):  # {pareto index: drop_id}
        for index, drop_id in named.items():
            if (result := run.result(int(drop_id))) is not None:
                drops[int(index)] = result
    elif isinstance(named, list) and len(named) == len(knee_indices):  # in knee order
        for index, drop_id in zip(knee_indices.tolist(), named):
            if (result := run.result(int(drop_id))) is not None:
                drops[index] = result
    for index in knee_indices.tolist():
        if index not in drops:
            if (found := _find(run, pareto.designs[index], 'flexible', None,
                               published=True)) is not None:
                drops[index] = found
    return drops
