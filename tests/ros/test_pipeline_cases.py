"""`lg pipeline --cases config/cases/cs25.yaml` with 2 simulators: every case's published
drops in the bag, each the drop of its landing condition, and `lg report`'s per-case
sections, looked at in headless Chromium (a screenshot beside the test's output)."""
from __future__ import annotations

from collections import defaultdict

import numpy as np
import pytest
import yaml

from lg_ros.cases import load_cases
from lg_ros.model import evaluate_designs, load_gear_params

from support import REPO
from support.nodejs import BROWSER_SCRIPTS, run_node
from support.reportcheck import check_files
from support.ros_nodes import run_quick_pipeline

pytestmark = pytest.mark.heavy

CASES = REPO / 'config' / 'cases' / 'cs25.yaml'


@pytest.fixture(scope='module')
def cases_run(installed, tmp_path_factory):
    run = run_quick_pipeline('cases', tmp_path_factory.mktemp('bags'), simulators=2,
                             cases=CASES)
    from rosbags.highlevel import AnyReader
    results, series = {}, defaultdict(int)
    with AnyReader([run.bag_dir]) as reader:
        for connection, _, raw in reader.messages():
            if connection.topic == '/landing_gear/drop_result':
                msg = reader.deserialize(raw, connection.msgtype)
                results[int(msg.drop_id)] = msg
            elif connection.topic == '/landing_gear/gear_state':
                series[int(reader.deserialize(raw, connection.msgtype).drop_id)] += 1
            elif connection.topic == '/landing_gear/run_config':
                config = yaml.safe_load(reader.deserialize(raw, connection.msgtype).data)
    return run, config, results, series


def test_the_bag_holds_every_cases_published_drops(cases_run):
    run, config, results, series = cases_run
    cases = load_cases(CASES)
    gear = load_gear_params()
    named = config['drops']['cases']
    assert list(named) == list(cases.names)
    knee = np.flatnonzero(np.array(run.result.pareto.knee)).tolist()
    assert knee and all(sorted(named[c]['knee']) == knee for c in cases.names)
    designs = np.reshape(run.result.pareto.designs, (-1, 4))
    for case, case_gear in zip(cases.cases, cases.gears(gear)):
        drops = [(named[case.name]['improved_baseline'], case_gear, gear.design)]
        drops += [(named[case.name]['knee'][i], case_gear.replace(V0=6.5e-3), designs[i])
                  for i in knee]
        for drop_id, drop_gear, design in drops:
            msg = results[drop_id]
            assert series[drop_id] > 1000, (case.name, drop_id)   # its time series, at 1 kHz
            assert (msg.drop_mass, msg.sink_speed, msg.lift_factor) == (
                drop_gear.M, drop_gear.v0, drop_gear.lift_factor), case.name
            expected = evaluate_designs(drop_gear, np.array([design]))
            assert list(msg.objectives) == expected.objectives[0].tolist(), (case.name, drop_id)
    # SCM's evaluations: every design dropped once per case
    assert run.result.evaluations == 3 * config['result']['evaluations']


@pytest.fixture(scope='module')
def cases_report(cases_run, tmp_path_factory):
    from lg_ros.cli import main
    out = tmp_path_factory.mktemp('cases_report')
    assert main(['report', str(cases_run[0].bag_dir), '--out', str(out)]) == 0
    return out


def test_the_report_has_the_per_case_sections(cases_report):
    check_files(cases_report, cases=True)
    md = (cases_report / 'report.md').read_text()
    for heading in ('## Landing cases', '### Governing case of each objective',
                    '### Margin to bottoming in the reserve cases'):
        assert heading in md
    for name in load_cases(CASES).names:
        assert md.count(f'| {name} | ') >= 2      # baseline and chosen optimum
    assert 'the bag holds' not in md              # the drop counts add up


@pytest.mark.browser
def test_the_per_case_sections_in_the_browser(cases_report, tmp_path):
    screenshot = tmp_path / 'report-cases.png'
    seen = run_node(BROWSER_SCRIPTS / 'report_page.mjs', cases_report / 'report.html',
                    screenshot)
    assert seen['errors'] == []
    assert all(image['complete'] and image['naturalWidth'] > 0 for image in seen['images'])
    assert 'Landing cases' in seen['text'] and 'reserve_energy' in seen['text']
    assert screenshot.stat().st_size > 10_000
    print(f'screenshot: {screenshot}')
