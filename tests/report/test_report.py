"""`lg report` on bags of a real tiny run: files, figures, numbers, read-only and partial bags.

The numbers in report.md are checked against values recomputed here from the bag's
messages, decoded with `mcap` + `mcap-ros2-support` (not rosbags, not lg_ros.report).
"""
from __future__ import annotations

import contextlib
import io
import os
import re
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image

import runbag
from lg_ros.report.figures import FIGURES

ROOT = Path(__file__).resolve().parents[2]
PAPER = {'peak |a|': '-18 %', '∫a² dt (F1)': '-6 %', 'efficiency η': '+10 %',
         'max stroke': '+19 %', 'peak mean stress rod 1 (F3)': '-18 %',
         'settling time t_b (F4)': '+0.53 s'}


# --- independent decoding and parsing ------------------------------------------------

def decode(bag: Path) -> dict[str, list]:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out: dict[str, list] = {}
    for path in bag.glob('*.mcap'):
        with path.open('rb') as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            for _, channel, _, msg in reader.iter_decoded_messages(
                    topics=['/landing_gear/drop_result', '/landing_gear/scm/pareto',
                            '/landing_gear/scm/progress', '/landing_gear/run_config']):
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


def lg(*args: str) -> subprocess.CompletedProcess:
    """Run `lg` in this process (the read-only test runs it as a subprocess)."""
    from lg_ros.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(list(args))
    return subprocess.CompletedProcess(args, code, out.getvalue(), err.getvalue())


# --- the full bag ----------------------------------------------------------------------

def test_every_figure_and_both_files(full_report):
    code, out = full_report
    assert code == 0
    md, html = (out / 'report.md').read_text(), (out / 'report.html').read_text()
    for spec in FIGURES.values():
        assert (out / spec.filename).is_file(), spec.filename
        assert f']({spec.filename})' in md
    # One self-contained page: every figure inlined, nothing linked.
    assert html.count('src="data:image/png;base64,') == len(FIGURES)
    assert '.png"' not in html
    assert '<table>' in html and 'Baseline vs chosen optimum' in html


def test_figures_are_nonempty_images_of_the_expected_size(full_report):
    _, out = full_report
    for spec in FIGURES.values():
        with Image.open(out / spec.filename) as img:
            assert img.format == 'PNG'
            assert img.size == spec.size_px, spec.filename
            grey = np.asarray(img.convert('L'), dtype=float)
        ink = np.mean(grey < 200)     # share of non-background pixels
        assert 0.01 < ink < 0.6, f'{spec.filename}: {ink:.3f} of the image is drawn'


def test_numbers_equal_those_recomputed_from_the_messages(full_bag, full_report):
    _, out = full_report
    tables = md_tables((out / 'report.md').read_text())
    msgs = decode(full_bag)
    results = {m.drop_id: m for m in msgs['/landing_gear/drop_result']}
    pareto = msgs['/landing_gear/scm/pareto'][-1]
    progress = msgs['/landing_gear/scm/progress'][-1]
    F = np.array(pareto.objectives).reshape(pareto.n_points, 4)
    X = np.array(pareto.designs).reshape(pareto.n_points, 4)
    knee = np.flatnonzero(pareto.knee)
    chosen = int(knee[np.argmin(F[knee, 0])])
    # Baselines and knee drops: the drop ids that run_config names.
    drops = yaml.safe_load(msgs['/landing_gear/run_config'][-1].data)['drops']
    base = results[drops['improved_baseline']]
    conv = results[drops['conventional_baseline']]
    best = results[drops['knee'][chosen]]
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
    assert int(cost['evaluations (drops simulated)']) == progress.evaluations
    assert int(cost['cache hits']) == progress.cache_hits
    assert close(cost['wall time [s]'], progress.elapsed)
    assert int(cost['DropResult messages (evaluations + published drops)']) == len(results)
    assert int(cost['knee points']) == len(knee)


def test_choose_picks_the_knee_point_and_rejects_a_non_knee(full_bag, run_data, tmp_path):
    F4 = run_data.pareto_f[run_data.knee, 3]
    want = int(run_data.knee[np.argmin(F4)])
    done = lg('report', str(full_bag), '--out', str(tmp_path / 'f4'), '--choose', 'F4')
    assert done.returncode == 0, done.stderr
    assert f'Chosen optimum: Pareto #{want} (lowest F4' in (tmp_path / 'f4' / 'report.md').read_text()
    not_knee = sorted(set(range(len(run_data.pareto_x))) - set(run_data.knee.tolist()))
    bad = lg('report', str(full_bag), '--out', str(tmp_path / 'bad'), '--choose',
             str(not_knee[0] if not_knee else 10_000))
    assert bad.returncode == 2
    assert bad.stderr.count('\n') == 1 and 'not a knee point' in bad.stderr


def test_not_a_bag_is_a_one_line_error(tmp_path):
    done = lg('report', str(tmp_path), '--out', str(tmp_path / 'out'))
    assert done.returncode == 2
    assert 'not a rosbag2 directory' in done.stderr and done.stderr.count('\n') == 1


# --- read-only and partial bags --------------------------------------------------------

def _snapshot(path: Path) -> dict[str, tuple[int, int]]:
    return {str(p.relative_to(path)): (p.stat().st_size, p.stat().st_mtime_ns)
            for p in sorted(path.rglob('*'))} | {'.': (0, path.stat().st_mtime_ns)}


def test_report_runs_on_a_read_only_bag(full_bag, tmp_path):
    bag = tmp_path / 'ro' / full_bag.name
    shutil.copytree(full_bag, bag)
    for p in [bag, *bag.iterdir()]:
        p.chmod(p.stat().st_mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))
    bag.parent.chmod(0o555)
    before = _snapshot(bag.parent)
    out = tmp_path / 'out'
    command = [sys.executable, '-c', 'import sys; from lg_ros.cli import main; sys.exit(main())',
               'report', str(bag), '--out', str(out)]
    if os.geteuid() == 0 and shutil.which('unshare'):
        # root ignores file modes: make the bag's directory a read-only mount instead.
        ro = str(bag.parent)
        script = f'mount --bind {ro} {ro} && mount -o remount,ro,bind {ro} && exec "$@"'
        command = ['unshare', '-m', 'sh', '-c', script, 'sh', *command]
    try:
        done = subprocess.run(command, capture_output=True, text=True, cwd=tmp_path,
                              timeout=300)
        assert done.returncode == 0, done.stderr
        assert (out / 'report.html').is_file()
        assert _snapshot(bag.parent) == before
    finally:
        bag.parent.chmod(0o755)


def test_missing_topics_are_named_and_the_possible_figures_made(run_data, tmp_path):
    bag = runbag.write_bag(run_data, tmp_path / 'partial',
                           omit=('gear_state', 'strut_stress', 'progress'))
    out = tmp_path / 'out'
    done = lg('report', str(bag), '--out', str(out))
    assert done.returncode == 3
    for topic in ('/landing_gear/gear_state', '/landing_gear/strut_stress',
                  '/landing_gear/scm/progress'):
        assert topic in done.stderr
        assert topic in (out / 'report.md').read_text()
    made = {key for key, spec in FIGURES.items() if (out / spec.filename).is_file()}
    assert made == {'fig3', 'fig4', 'fig5'}
    md = (out / 'report.md').read_text()
    assert 'Baseline vs chosen optimum' in md and 'Knee set' in md   # from DropResult alone
    assert (out / 'report.html').is_file()


def test_missing_conventional_drop_is_simulated_and_said_so(run_data, tmp_path):
    from lg_ros.model import simulate_drop

    conventional = run_data.published[0]
    assert conventional.model == 'two_mass'
    bag = runbag.write_bag(run_data, tmp_path / 'no_conv', omit_drops=(conventional.drop_id,))
    done = lg('report', str(bag), '--out', str(tmp_path / 'out'))
    assert done.returncode == 0, done.stderr
    md = (tmp_path / 'out' / 'report.md').read_text()
    table2 = {r['model']: r for r in md_tables(md)['Peak vertical ground force (Table 2 analogue)']}
    row = table2['conventional model (two-mass + linear)']
    assert row['source'] == 'simulated by lg report'
    again = simulate_drop(run_data.params, design=run_data.baseline_design, model='two_mass',
                          tire_model='linear')
    assert close(row['peak ground force [N]'], float(again.metrics['peak_tire_force']))
    assert (tmp_path / 'out' / FIGURES['fig3'].filename).is_file()
    refused = lg('report', str(bag), '--out', str(tmp_path / 'out2'), '--no-run-missing')
    assert refused.returncode == 3 and 'conventional' in refused.stderr
