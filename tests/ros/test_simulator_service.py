"""simulator_node's services against lg_ros.model in this process: same numbers, and bad
requests answered with per-design errors while the node keeps serving."""
from __future__ import annotations

import math
import sys

import numpy as np
import pytest

from support.ros_nodes import start_process

EVALUATE = '/landing_gear/simulator/evaluate'
RUN_DROP = '/landing_gear/simulator/run_drop'


@pytest.fixture(scope='module')
def simulator(tmp_path_factory):
    log = tmp_path_factory.mktemp('simulator') / 'simulator.log'
    proc = start_process([sys.executable, '-m', 'lg_ros.nodes.simulator_node'], log)
    yield proc
    assert proc.stop() == 0, proc.output()


@pytest.fixture(scope='module')
def services(simulator, ros):
    from lg_interfaces.srv import EvaluateDesigns, RunDrop
    return ros.client(EvaluateDesigns, EVALUATE), ros.client(RunDrop, RUN_DROP)


@pytest.fixture(scope='module')
def gear():
    from lg_ros.model import load_gear_params
    return load_gear_params()


def evaluate(ros, client, designs, **fields):
    from lg_interfaces.srv import EvaluateDesigns
    flat = np.asarray(designs, dtype=float).ravel().tolist()
    fields.setdefault('n_designs', len(flat) // 4)
    return ros.call(client, EvaluateDesigns.Request(designs=flat, **fields))


def random_designs(n: int, seed: int) -> np.ndarray:
    from lg_ros.model import draw_designs
    return draw_designs(n, seed)


@pytest.mark.parametrize('n', [1, 64, 1000])
def test_evaluate_matches_evaluate_designs(ros, services, gear, n):
    from lg_ros.model import METRIC_NAMES, evaluate_designs
    designs = random_designs(n, seed=n)
    response = evaluate(ros, services[0], designs)
    expected = evaluate_designs(gear, designs, 'flexible', 'hybrid')
    assert len(response.ok) == n
    np.testing.assert_array_equal(np.asarray(response.ok), expected.ok)
    np.testing.assert_array_equal(np.reshape(response.objectives, (n, 4)), expected.objectives)
    assert list(response.error) == expected.errors
    assert list(response.metric_names) == list(METRIC_NAMES)
    metrics = np.reshape(response.metrics, (n, len(METRIC_NAMES)))
    for j, name in enumerate(METRIC_NAMES):
        np.testing.assert_array_equal(metrics[:, j], expected.metrics[name])
    assert expected.ok.any()  # the comparison covered real drops, not only failures


def test_malformed_requests_get_per_design_errors(ros, services, gear):
    from lg_ros.model import evaluate_designs
    ev, _ = services
    good = gear.design
    nan = [math.nan, *good[1:]]
    out_of_bounds = [9e6, *good[1:]]

    wrong_length = evaluate(ros, ev, [1.0, 2.0, 3.0, 4.0, 5.0], n_designs=2)
    assert list(wrong_length.ok) == [False, False]
    assert all('expected 4 * n_designs = 8' in e for e in wrong_length.error)
    assert np.isnan(wrong_length.objectives).all()

    mixed = evaluate(ros, ev, [nan, good, out_of_bounds])
    assert list(mixed.ok) == [False, True, False]
    assert 'P0 = nan is not finite' in mixed.error[0]
    assert mixed.error[1] == ''
    assert 'outside' in mixed.error[2]
    objectives = np.reshape(mixed.objectives, (3, 4))
    assert np.isnan(objectives[[0, 2]]).all() and np.isfinite(objectives[1]).all()

    for field, value in (('model', 'rigid'), ('tire_model', 'bias-ply')):
        unknown = evaluate(ros, ev, [good], **{field: value})
        assert list(unknown.ok) == [False] and repr(value) in unknown.error[0]

    ids = evaluate(ros, ev, [good, good], drop_ids=[7])
    assert list(ids.ok) == [False, False] and 'drop_ids has 1 values' in ids.error[0]

    ping = evaluate(ros, ev, [])
    assert list(ping.ok) == [] and list(ping.objectives) == []

    # ... and the node still answers, correctly.
    after = evaluate(ros, ev, [good])
    np.testing.assert_array_equal(np.reshape(after.objectives, (1, 4)),
                                  evaluate_designs(gear, [good]).objectives)


def test_run_drop_empty_design_is_the_baseline(ros, services, gear):
    from lg_interfaces.srv import RunDrop
    from lg_ros.model import simulate_drop
    _, run_drop = services
    response = ros.call(run_drop, RunDrop.Request())
    result = response.result
    expected = simulate_drop(gear, design=gear.design, model='flexible', tire_model='hybrid')
    assert result.ok and result.model == 'flexible' and result.tire_model == 'hybrid'
    np.testing.assert_array_equal(result.design, np.asarray(gear.design))
    np.testing.assert_array_equal(result.objectives, expected.objectives)
    assert result.peak_tire_force == expected.metrics['peak_tire_force']

    conventional = ros.call(run_drop, RunDrop.Request(model='two_mass', tire_model='linear'))
    assert conventional.result.ok and conventional.result.model == 'two_mass'
    assert conventional.result.drop_id != result.drop_id

    bad = ros.call(run_drop, RunDrop.Request(design=[1.0, 2.0]))
    assert not bad.result.ok and 'must have 4 values' in bad.result.error
    assert np.isnan(bad.result.objectives).all()


def test_landing_condition_in_requests(ros, services, gear):
    """drop_mass, sink_speed and lift_factor set M, v0 and the lift; 0 or NaN keep the gear's;
    a bad value is that request's error, and the node goes on serving."""
    from lg_interfaces.srv import RunDrop
    from lg_ros.model import evaluate_designs, simulate_drop
    ev, run_drop = services
    heavy = gear.replace(M=4500.0, v0=3.05, lift_factor=0.5)
    condition = {'drop_mass': 4.5e3, 'sink_speed': 3.05, 'lift_factor': 0.5}
    drop = ros.call(run_drop, RunDrop.Request(**condition)).result
    expected = simulate_drop(heavy, design=gear.design)
    assert drop.ok
    np.testing.assert_array_equal(drop.objectives, expected.objectives)
    assert (drop.drop_mass, drop.sink_speed, drop.lift_factor) == (4500.0, 3.05, 0.5)
    assert drop.gas_volume == gear.V0
    default = ros.call(run_drop, RunDrop.Request(drop_mass=math.nan, sink_speed=0.0)).result
    assert (default.drop_mass, default.sink_speed, default.lift_factor) == (
        gear.M, gear.v0, gear.lift_factor)
    np.testing.assert_array_equal(default.objectives, simulate_drop(gear).objectives)

    designs = random_designs(8, seed=3)
    batch = evaluate(ros, ev, designs, **condition)
    np.testing.assert_array_equal(np.reshape(batch.objectives, (8, 4)),
                                  evaluate_designs(heavy, designs).objectives)

    for field, value, words in (('drop_mass', -3000.0, 'must be > 0'),
                                ('sink_speed', math.inf, 'is not finite'),
                                ('lift_factor', 1.5, 'must be in [0, 1]')):
        bad = ros.call(run_drop, RunDrop.Request(**{field: value})).result
        assert not bad.ok and bad.error.startswith(field) and words in bad.error, bad.error
        assert '\n' not in bad.error
        refused = evaluate(ros, ev, designs[:2], **{field: value})
        assert list(refused.ok) == [False, False]
        assert all(e.startswith(field) for e in refused.error)
    after = evaluate(ros, ev, designs[:1])
    np.testing.assert_array_equal(np.reshape(after.objectives, (1, 4)),
                                  evaluate_designs(gear, designs[:1]).objectives)


def test_a_submitted_batch_is_evaluated_before_its_result_is_asked_for(ros, services, gear):
    """ServiceEvaluator.submit (what SCM's prefetch calls) returns with the requests out:
    the simulator evaluates and publishes the designs while the caller does other work."""
    import time

    from lg_interfaces.msg import DropResult
    from lg_ros.model import evaluate_designs
    from lg_ros.nodes.evaluation import ServiceEvaluator
    from lg_ros.nodes.qos import series_qos
    first_id = 7_000_000
    published = set()
    subscription = ros.node.create_subscription(
        DropResult, '/landing_gear/drop_result',
        lambda msg: published.add(msg.drop_id), series_qos())
    try:
        deadline = time.monotonic() + 30
        while not subscription.get_publisher_count():
            assert time.monotonic() < deadline, 'drop_result never matched'
            time.sleep(0.01)
        designs = random_designs(40, seed=11)
        ids = set(range(first_id, first_id + len(designs)))
        evaluator = ServiceEvaluator(ros.node, [EVALUATE], request_size=16,
                                     allocate_ids=lambda n: range(first_id, first_id + n))
        submitted = evaluator.submit(gear, designs)
        while not ids <= published:
            assert time.monotonic() < deadline + 60, f'{len(ids - published)} not published'
            time.sleep(0.01)
        got = submitted.result()
    finally:
        ros.node.destroy_subscription(subscription)
    expected = evaluate_designs(gear, designs, 'flexible', 'hybrid')
    assert got.ok.tolist() == expected.ok.tolist() and expected.ok.any()
    np.testing.assert_array_equal(got.objectives, expected.objectives)
    assert got.errors == expected.errors


def test_clients_are_made_anew_while_no_simulator_is_up(ros, services, gear):
    """A wait with no simulator up renews every client every `renew_after` s (rmw can leave
    an old client unmatched to a restarted server); the old clients are destroyed, and a
    renewed client reaches a live simulator."""
    import time

    from lg_ros.model import evaluate_designs
    from lg_ros.nodes.evaluation import EvaluationCancelled, ServiceEvaluator
    before = len(list(ros.node.clients))
    stop_at = time.monotonic() + 2.0
    absent = ServiceEvaluator(ros.node, ['/landing_gear/absent/evaluate'], renew_after=0.3,
                              cancelled=lambda: time.monotonic() > stop_at)
    first = absent.simulators[0].client
    with pytest.raises(EvaluationCancelled):
        absent(gear, random_designs(1, seed=3))
    assert absent.simulators[0].client is not first
    assert len(list(ros.node.clients)) == before + 1     # the renewed ones were destroyed
    ros.node.destroy_client(absent.simulators[0].client)

    evaluator = ServiceEvaluator(ros.node, [EVALUATE])
    evaluator.renew_clients()
    designs = random_designs(8, seed=4)
    got = evaluator(gear, designs)
    np.testing.assert_array_equal(got.objectives, evaluate_designs(gear, designs).objectives)
