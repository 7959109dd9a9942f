"""Checks of a finished report against its bag, shared by the report tests and the e2e test.

Values are recomputed from the bag's messages decoded with `mcap` + `mcap-ros2-support`
(neither rosbags nor lg_ros.report), and compared with the tables parsed from report.md.
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import yaml

from lg_ros.report.figures import CASE_FIGURES, FIGURES

from support.figurecheck import check_figures  # noqa: F401 - the report tests' import

PAPER = {'peak |a|': '-18 %', '∫a² dt (F1)': '-6 %', 'efficiency η': '+10 %',
         'max stroke': '+19 %', 'peak mean stress rod 1 (F3)': '-18 %',
         'settling time t_b (F4)': '+0.53 s'}


# --- independent decoding and parsing ------------------------------------------------

def decode(bag: Path) -> dict[str, list]:
    """The report's topics, and the drop ids of the TireForce samples (not the samples)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out: dict[str, list] = {'tire_force_drop_ids': []}
    for path in bag.glob('*.mcap'):
        with path.open('rb') as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            for _, channel, _, msg in reader.iter_decoded_messages(
                    topics=['/landing_gear/drop_result', '/landing_gear/scm/pareto',
                            '/landing_gear/scm/progress', '/landing_gear/run_config',
                            '/landing_gear/tire_force']):
                if channel.topic == '/landing_gear/tire_force':
                    out['tire_force_drop_ids'].append(msg.drop_id)
                else:
                    out.setdefault(channel.topic, []).append(msg)
    return out


def md_tables(text: str) -> dict[str, list[dict[str, str]]]:
    """Tables of report.md by the heading above them: rows as {header: cell}."""
    tables, heading, lines = {}, None, text.splitlines()
    i = 0
    while i < len(lines):
        if lines[i].startswith('## '):
            heading = lines[i][3:].strip()
        if lines[i].startswith('| ') and i + 1 < len(lines) and lines[i + 1].startswith('| ---'):
            headers = [c.strip() for c in lines[i].strip('|').split(' | ')]
            rows = []
            i += 2
            while i < len(lines) and lines[i].startswith('| '):
                cells = lines[i].strip('|').split(' | ')
                rows.append(dict(zip(headers, (c.strip().replace('\\|', '|') for c in cells))))
                i += 1
            tables[heading] = rows
            continue
        i += 1
    return tables


def number(cell: str) -> float:
    return float(re.match(r'[-+]?[\d.]+(e[-+]?\d+)?', cell.strip()).group(0))


def close(cell: str, value: float, digits: int = 6) -> bool:
    """The cell shows `value` to its printed precision (6 significant digits)."""
    return abs(number(cell) - value) <= 0.51 * 10 ** (np.floor(np.log10(abs(value)))
                                                       - digits + 1) if value else \
        number(cell) == 0.0



def published_drops(msgs: dict[str, list]):
    """(improved baseline, conventional baseline, {Pareto index: knee drop}) DropResults.

    run_config names their drop ids; without those keys, the last DropResult of the
    baseline design (flexible + hybrid; two_mass + linear) and of each knee design.
    """
    results = msgs['/landing_gear/drop_result']
    by_id = {m.drop_id: m for m in results}
    config = yaml.safe_load(msgs['/landing_gear/run_config'][-1].data)
    pareto = msgs['/landing_gear/scm/pareto'][-1]
    X = np.array(pareto.designs).reshape(pareto.n_points, 4)
    knee = np.flatnonzero(pareto.knee)
    drops = config.get('drops') or {}

    def last(design, model, tire=None):
        return next(m for m in reversed(results) if m.model == model
                    and (tire is None or m.tire_model == tire)
                    and np.array_equal(np.array(m.design), np.asarray(design, float)))

    base_design = config['baseline_design']
    base = (by_id[drops['improved_baseline']] if 'improved_baseline' in drops
            else last(base_design, 'flexible', 'hybrid'))
    conv = (by_id[drops['conventional_baseline']] if 'conventional_baseline' in drops
            else last(base_design, 'two_mass', 'linear'))
    knee_map = drops.get('knee')
    if isinstance(knee_map, dict):
        knees = {int(i): by_id[int(d)] for i, d in knee_map.items()}
    elif isinstance(knee_map, list):
        knees = {int(i): by_id[int(d)] for i, d in zip(knee, knee_map)}
    else:
        knees = {int(i): last(X[i], 'flexible') for i in knee}
    return base, conv, knees


def check_files(out: Path, cases: bool = False) -> None:
    """Every figure (the landing cases' only for a run with `cases`), inlined."""
    md, html = (out / 'report.md').read_text(), (out / 'report.html').read_text()
    figures = [*FIGURES.values(), *(CASE_FIGURES.values() if cases else ())]
    for spec in figures:
        assert (out / spec.filename).is_file(), spec.filename
        assert f']({spec.filename})' in md
    assert cases or not any((out / s.filename).exists() for s in CASE_FIGURES.values())
    # One self-contained page: every figure inlined, nothing linked.
    assert html.count('src="data:image/png;base64,') == len(figures)
    assert '.png"' not in html
    assert '<table>' in html and 'Baseline vs chosen optimum' in html


def check_numbers(bag: Path, out: Path) -> None:
    tables = md_tables((out / 'report.md').read_text())
    msgs = decode(bag)
    pareto = msgs['/landing_gear/scm/pareto'][-1]
    progress = msgs['/landing_gear/scm/progress'][-1]
    F = np.array(pareto.objectives).reshape(pareto.n_points, 4)
    X = np.array(pareto.designs).reshape(pareto.n_points, 4)
    knee = np.flatnonzero(pareto.knee)
    chosen = int(knee[np.argmin(F[knee, 0])])
    base, conv, knees = published_drops(msgs)
    best = knees[chosen]
    assert (base.model, base.tire_model, conv.model, conv.tire_model) == (
        'flexible', 'hybrid', 'two_mass', 'linear')
    assert np.array_equal(np.array(best.design), X[chosen])

    rows = {r['quantity']: r for r in tables['Baseline vs chosen optimum']}
    expected = {
        'peak |a|': (base.peak_acceleration, best.peak_acceleration),
        '∫a² dt (F1)': (base.objectives[0], best.objectives[0]),
        'efficiency η': (base.efficiency, best.efficiency),
        'max stroke': (base.max_stroke, best.max_stroke),
        'peak mean stress rod 1 (F3)': (base.objectives[2], best.objectives[2]),
        'settling time t_b (F4)': (base.settling_time, best.settling_time),
    }
    assert set(rows) == set(expected)
    for name, (b, c) in expected.items():
        row = rows[name]
        assert close(row['baseline'], b) and close(row['optimum'], c), name
        if name.startswith('settling'):
            assert row['change'] == f'{c - b:+.3f} s'
        else:
            assert row['change'] == f'{100 * (c - b) / abs(b):+.2f} %'
        assert row['paper'] == PAPER[name]

    table2 = {r['model']: r for r in tables['Peak vertical ground force (Table 2 analogue)']}
    improved = table2['improved model (flexible + hybrid)']
    conventional = table2['conventional model (two-mass + linear)']
    assert close(improved['peak ground force [N]'], base.peak_tire_force)
    assert close(conventional['peak ground force [N]'], conv.peak_tire_force)
    assert close(table2['ratio conventional / improved']['peak ground force [N]'],
                 conv.peak_tire_force / base.peak_tire_force)
    assert table2['ratio conventional / improved']['paper [N]'] == '0.76'

    knee_rows = tables['Knee set']
    assert [int(r['#']) for r in knee_rows] == knee.tolist()
    for r in knee_rows:
        i = int(r['#'])
        for col, v in zip(('P0 [Pa]', 'A0 [m^2]', 'k2 [N/m]', 'c2 [N*s/m]'), X[i]):
            assert close(r[col], v)
        for col, v in zip(('F1 [(m/s^2)^2*s]', 'F2 [-]', 'F3 [Pa]', 'F4 [s]'), F[i]):
            assert close(r[col], v)
        assert (r['chosen'] == 'yes') == (i == chosen)

    cost = {r['quantity']: r['value'] for r in tables["Run's cost"]}
    config = yaml.safe_load(msgs['/landing_gear/run_config'][-1].data)
    summary = config['result']
    assert int(cost['SCM evaluations (distinct designs)']) == summary['evaluations']
    assert int(cost['cache hits']) == summary['cache_hits']
    assert close(cost['wall time [s]'], summary['wall_time'])
    # The run's summary and its last progress message agree on the counts.
    assert (summary['evaluations'], summary['cache_hits']) == (progress.evaluations,
                                                               progress.cache_hits)
    assert cost['Pareto candidate cells per level'] == ', '.join(
        str(c) for c in summary['candidates_per_level'])
    assert int(cost['knee points']) == len(knee)
    check_drop_counts(msgs, tables['DropResult messages in the bag'], config, pareto, knee)


def id_set(cell: str) -> set[int]:
    """'0-2, 5' -> {0, 1, 2, 5}."""
    out = set()
    for part in filter(None, (p.strip() for p in cell.split(','))):
        lo, _, hi = part.partition('-')
        out.update(range(int(lo), int(hi or lo) + 1))
    return out


def check_drop_counts(msgs: dict[str, list], rows: list[dict[str, str]], config: dict,
                      pareto, knee: np.ndarray) -> None:
    """The table of DropResult messages against the bag: every message counted once; the
    published drops are those with time series; the normalising baseline is the baseline
    design's drop whose |objectives| are the ParetoSet's objective scales; the rest are
    SCM's evaluations, as many as SCM says it made (this run was not resumed)."""
    results = msgs['/landing_gear/drop_result']
    by_id = {m.drop_id: m for m in results}
    table = {r['drops']: r for r in rows}
    n = {kind: int(r['messages']) for kind, r in table.items()}
    ids = {kind: id_set(r['drop ids']) for kind, r in table.items()}
    assert n['all DropResult messages'] == len(results)
    assert sum(v for k, v in n.items() if k != 'all DropResult messages') == len(results)
    repeats = len(results) - len(by_id)
    assert n.get('repeats (a re-sent design answered twice)', 0) == repeats
    published = {k: ids[k] for k in ('conventional baseline drop (published)',
                                     'improved baseline drop (published)',
                                     'knee design drops (published)')}
    assert set().union(*published.values()) == set(msgs['tire_force_drop_ids'])
    baseline = np.array(config['baseline_design'], dtype=float)
    [conv] = published['conventional baseline drop (published)']
    [improved] = published['improved baseline drop (published)']
    assert by_id[conv].model == 'two_mass' and by_id[improved].model == 'flexible'
    assert np.array_equal(by_id[improved].design, baseline)
    X = np.array(pareto.designs).reshape(pareto.n_points, 4)
    assert sorted(tuple(by_id[i].design) for i in published['knee design drops (published)']) \
        == sorted(tuple(x) for x in X[knee])
    [scales] = ids['baseline evaluation (normalises the objectives)']
    assert scales not in set(msgs['tire_force_drop_ids'])
    assert np.array_equal(by_id[scales].design, baseline)
    assert np.allclose(np.abs(by_id[scales].objectives), pareto.objective_scales, rtol=1e-12)
    evaluations = ids['SCM evaluations']
    assert evaluations == set(by_id) - set().union(*published.values()) - {scales}
    assert n['SCM evaluations'] == len(evaluations) == config['result']['evaluations']
