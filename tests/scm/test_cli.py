"""`lg optimise` end to end on the gear (a shrunken quick config), and its bad-input paths."""
import csv
import json
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
LG = [sys.executable, '-c', 'import sys; from lg_ros.cli import main; sys.exit(main())']


def _lg(*args, **kw):
    return subprocess.run(LG + list(args), capture_output=True, text=True, cwd=ROOT, **kw)


@pytest.fixture(scope='module')
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp('optimise')
    # 3^4 coarse cells only: ~130 drops through the whole pipeline (refinement is tested
    # in test_optimise.py; the quick config's own run is in bench/bench_scm.py)
    proc = _lg('optimise', '--config', 'config/scm_quick.yaml', '--set', 'divisions=3',
               '--set', 'levels=0', '--set', 'knee_k=5', '--checkpoint', str(out / 'ck.ckpt'),
               '--out', str(out), timeout=600)
    assert proc.returncode == 0, proc.stderr
    return out, proc


def test_outputs(run):
    out, proc = run
    summary = json.loads((out / 'summary.json').read_text())
    rows = list(csv.DictReader(open(out / 'pareto.csv')))
    knee = list(csv.DictReader(open(out / 'knee.csv')))
    assert len(rows) == summary['pareto_points'] > 5
    assert len(knee) == summary['knee_points'] >= 5
    assert {r['index'] for r in knee} == {r['index'] for r in rows if r['knee'] == '1'}
    for r in rows:
        for name in ('P0', 'A0', 'k2', 'c2', 'F1', 'F4', 'efficiency', 'max_stroke'):
            float(r[name])
        assert float(r['F2']) < 0 and float(r['F2_normalised']) < 0
    assert (out / 'pareto.png').stat().st_size > 10000
    assert summary['config']['divisions'] == 3 and len(summary['levels']) == 1
    assert [q['quantity'] for q in summary['chosen']['comparison']][0] == 'peak |a|'
    # the chosen design is the knee point of lowest F1
    chosen = min(knee, key=lambda r: float(r['F1']))
    assert float(chosen['P0']) == summary['chosen']['design']['P0']
    assert 'Pareto points' in proc.stdout and 'SCM level' in proc.stderr   # the tqdm bar


def test_rerun_resumes_from_the_checkpoint_without_simulating(run):
    out, first = run
    proc = _lg('optimise', '--config', 'config/scm_quick.yaml', '--set', 'divisions=3',
               '--set', 'levels=0', '--set', 'knee_k=5', '--checkpoint', str(out / 'ck.ckpt'),
               '--out', str(out / 'again'), '--no-progress', '--choose', 'paper', timeout=600)
    assert proc.returncode == 0, proc.stderr
    a = json.loads((out / 'summary.json').read_text())
    b = json.loads((out / 'again' / 'summary.json').read_text())
    assert b['evaluated_this_process'] == 0 and b['resumed_from_checkpoint'] == a['evaluations']
    assert (out / 'pareto.csv').read_text() == (out / 'again' / 'pareto.csv').read_text()
    # --choose paper: the point closest to the paper's changes, beside the default choice
    assert b['chosen']['index'] == a['other']['index'] and 'paper' in b['chosen']['rule']
    assert b['other']['index'] == a['chosen']['index']
    assert 'closest to the paper' in proc.stdout and 'agree with the paper' in proc.stdout


@pytest.mark.parametrize('args,needle', [
    (['--set', 'levels=-1'], 'levels'),
    (['--set', 'colour=red'], "'colour'"),
    (['--set', 'divisions'], 'KEY=VALUE'),
    (['--config', 'no/such.yaml'], 'no/such.yaml'),
])
def test_bad_input_is_one_line_exit_2(args, needle, tmp_path):
    proc = _lg('optimise', '--config', 'config/scm_quick.yaml', *args, '--out', str(tmp_path),
               timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], proc.stderr


def test_checkpoint_of_other_settings_is_refused(run, tmp_path):
    out, _ = run
    proc = _lg('optimise', '--config', 'config/scm_quick.yaml', '--checkpoint',
               str(out / 'ck.ckpt'), '--out', str(tmp_path), '--no-progress', timeout=120)
    assert proc.returncode == 2 and 'different settings' in proc.stderr


def test_the_bar_names_each_stage_and_starts_a_new_bar_for_it(capsys):
    from lg_ros.progress_bar import LevelProgressBar
    bar = LevelProgressBar(enabled=True)
    bar.show(0, 2, 5, 10, 'running')
    bar.show(1, 2, 50, 100, 'running')
    bar.show(1, 2, 300, 3000, 'running', 'polish')
    bar.show(1, 2, 1, 17, 'running', 'drops')
    bar.close()
    err = capsys.readouterr().err
    for name, count in [('SCM level 1/2', '5/10'), ('SCM level 2/2', '50/100'),
                        ('SCM polish', '300/3000'), ('publishing drops', '1/17')]:
        assert re.search(rf'{re.escape(name)}.*{count}', err), (name, err)


def test_the_rate_counts_only_what_was_done_since_the_bar_appeared(capsys):
    from lg_ros.progress_bar import LevelProgressBar
    bar = LevelProgressBar(enabled=True)
    bar.show(1, 2, 208, 2099, 'running', 'polish')     # cached drops, counted at once
    time.sleep(0.2)
    bar.show(1, 2, 210, 2099, 'running', 'polish')
    bar.close()
    rates = [float(r) for r in re.findall(r'([0-9.]+)drop/s', capsys.readouterr().err)]
    assert rates and max(rates) < 100, rates     # 2 drops in 0.2 s, not 208 in no time
