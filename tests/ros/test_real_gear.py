"""simulator_node on a real gear (config/gears/nasa_tmx3561.yaml: gauge P0 with p_atm, a
hydraulic area, a table tire, a honeycomb lift, the rig's two masses), given as
`gear_file`, beside a real recorder.

A published RunDrop's GearState and StrutStress carry the hub acceleration, the lift and
both strut pressures of `simulate_drop` of the same gear, bit for bit: on the wire (this
process's subscription) and in the recorder's bag, read back with rosbags and with
mcap_ros2. A request's landing condition and a runtime gear-key set act on that gear; a bad
gear key at start-up is one line naming it and exit code 2.
"""
from __future__ import annotations

import math
import sys
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

from support import REPO
from support.ros_nodes import RemoteParameters, start_process

pytestmark = pytest.mark.heavy

GEAR_FILE = REPO / 'config' / 'gears' / 'nasa_tmx3561.yaml'
SIMULATOR = '/landing_gear/simulator'
SERIES = {'/landing_gear/gear_state': ('hub_acceleration', 'lift'),
          '/landing_gear/strut_stress': ('air_pressure', 'oil_pressure')}
# the message field -> simulate_drop's series
EXPECTED = {'hub_acceleration': 'hub_acceleration', 'lift': 'lift',
            'air_pressure': 'air_pressure', 'oil_pressure': 'oil_pressure',
            'time_in_drop': 't', 'stroke': 'stroke', 'strut_force': 'strut_force'}
DROP_ID = 4242


@pytest.fixture(scope='module')
def gear():
    from lg_ros.model import load_gear_params
    return load_gear_params(GEAR_FILE)


@pytest.fixture(scope='module')
def nodes(tmp_path_factory):
    """A recorder, then the simulator on the NASA gear waiting for it (min_subscribers)."""
    logs = tmp_path_factory.mktemp('real_gear')
    bag = logs / 'bag'
    recorder = start_process([sys.executable, '-m', 'lg_ros.nodes.recorder_node', '--ros-args',
                              '-p', f'output_dir:={bag}', '-p', 'idle_priority:=false',
                              '-p', 'drain_idle:=1.0'], logs / 'recorder.log')
    simulator = start_process([sys.executable, '-m', 'lg_ros.nodes.simulator_node',
                               '--ros-args', '-p', f'gear_file:={GEAR_FILE}',
                               '-p', 'min_subscribers:=1'], logs / 'simulator.log')
    yield {'recorder': recorder, 'simulator': simulator, 'bag': bag}
    for proc in (simulator, recorder):
        proc.stop()


@pytest.fixture(scope='module')
def published(nodes, ros, gear):
    """The messages of one published two-mass RunDrop (tire law left to the gear), as this
    process received them, and its DropResult; then both nodes stopped, the bag closed."""
    from lg_interfaces.msg import GearState, StrutStress
    from lg_interfaces.srv import RunDrop

    from lg_ros.nodes.qos import series_qos
    received = defaultdict(list)
    subscriptions = [ros.node.create_subscription(
        msg_type, topic, lambda msg, topic=topic: received[topic].append(msg), series_qos())
        for topic, msg_type in (('/landing_gear/gear_state', GearState),
                                ('/landing_gear/strut_stress', StrutStress))]
    run_drop = ros.client(RunDrop, f'{SIMULATOR}/run_drop', timeout=600)
    deadline = time.monotonic() + 60
    while not all(s.get_publisher_count() for s in subscriptions):
        assert time.monotonic() < deadline, nodes['simulator'].output()
        time.sleep(0.05)
    samples = round(gear.Tf / 1e-3) + 1
    result = ros.call(run_drop, RunDrop.Request(model='two_mass', publish=True,
                                                drop_id=DROP_ID), timeout=600).result
    assert result.ok, (result.error, nodes['simulator'].output())
    deadline = time.monotonic() + 120
    while not all(len(received[t]) >= samples for t in SERIES):
        assert time.monotonic() < deadline, ({t: len(received[t]) for t in SERIES},
                                             nodes['simulator'].output())
        time.sleep(0.05)
    for subscription in subscriptions:
        ros.node.destroy_subscription(subscription)
    return {'result': result, 'received': dict(received), 'samples': samples}


def expected_drop(gear):
    from lg_ros.model import simulate_drop
    return simulate_drop(gear, model='two_mass')


def check_series(messages: list, fields, expected, where: str) -> None:
    """Every sample's fields equal the expected series exactly (NaN-free real numbers)."""
    ordered = sorted(messages, key=lambda m: m.header.stamp.sec * 10**9 + m.header.stamp.nanosec)
    assert len(ordered) == len(expected.t), where
    for field in ('time_in_drop' if hasattr(ordered[0], 'time_in_drop') else 'strut_force',
                  *fields):
        got = np.array([float(getattr(m, field)) for m in ordered])
        want = np.asarray(getattr(expected, EXPECTED[field]), dtype=float)
        np.testing.assert_array_equal(got, want, err_msg=f'{where}: {field}')
        assert np.isfinite(want).all() and np.ptp(want) > 0, f'{where}: {field}'


def test_the_published_drop_carries_the_gears_new_outputs(published, gear):
    result = published['result']
    expected = expected_drop(gear)
    assert result.ok and result.model == 'two_mass' and result.tire_model == 'table', result.error
    np.testing.assert_array_equal(result.objectives, expected.objectives)
    assert result.max_stroke == expected.metrics['max_stroke']
    for topic, fields in SERIES.items():
        messages = [m for m in published['received'][topic] if m.drop_id == DROP_ID]
        check_series(messages, fields, expected, f'received {topic}')
    # What the fields mean, on this gear: the honeycomb holds its crush force, then lets go;
    # the air starts at the gauge charging pressure; oil runs above it while compressing.
    assert expected.lift.max() == pytest.approx(gear.honeycomb_force, rel=1e-12)
    assert expected.lift.min() == 0.0
    assert expected.air_pressure[0] == pytest.approx(gear.P0, rel=1e-9)
    assert (expected.oil_pressure > expected.air_pressure).any()


def test_requests_and_runtime_sets_act_on_the_gear(published, ros, gear):
    """After the published drop, before the bag test stops the nodes (module order): a drop
    mass moves the rig's upper mass with M; a gear key set at runtime is the next
    request's gear."""
    from lg_interfaces.srv import RunDrop

    from lg_ros.model import simulate_drop
    run_drop = ros.client(RunDrop, f'{SIMULATOR}/run_drop')
    heavier = ros.call(run_drop, RunDrop.Request(model='two_mass', drop_mass=gear.M + 200.0,
                                                 sink_speed=1.83)).result
    moved = gear.replace(M=gear.M + 200.0, upper_mass=gear.upper_mass + 200.0, v0=1.83)
    assert heavier.ok and heavier.drop_mass == moved.M, heavier.error
    np.testing.assert_array_equal(heavier.objectives,
                                  simulate_drop(moved, model='two_mass').objectives)
    refused = ros.call(run_drop, RunDrop.Request(lift_factor=0.5)).result
    assert not refused.ok and refused.error.startswith('lift_factor'), refused.error
    assert 'must be 0 with lift_model honeycomb' in refused.error, refused.error

    params = RemoteParameters(ros, SIMULATOR)
    assert params.set('xi_rebound', 0.5).successful         # a key the file leaves unset
    assert params.set('A_hyd', math.nan).successful         # back to its fallback, A
    changed = gear.replace(xi_rebound=0.5, A_hyd=None)
    drop = ros.call(run_drop, RunDrop.Request(model='two_mass')).result
    np.testing.assert_array_equal(drop.objectives,
                                  simulate_drop(changed, model='two_mass').objectives)
    assert drop.tire_model == 'table'
    params.refused('honeycomb_force', -1.0, '^honeycomb_force: must be > 0')
    params.refused('tire_table', [0.0, 0.0, 0.01], '^tire_table: expected pairs')
    params.refused('lift_model', 'spring', '^lift_model: must be one of constant, honeycomb')


def bag_messages(bag: Path) -> dict[str, dict[str, list]]:
    """decoder -> topic -> messages of the bag, decoded by rosbags and by mcap_ros2."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader
    out = {'rosbags': defaultdict(list), 'mcap_ros2': defaultdict(list)}
    with AnyReader([bag]) as reader:
        for connection, _, raw in reader.messages():
            if connection.topic in SERIES:
                out['rosbags'][connection.topic].append(
                    reader.deserialize(raw, connection.msgtype))
    with open(next(bag.glob('*.mcap')), 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _, channel, _, msg in reader.iter_decoded_messages(topics=list(SERIES)):
            out['mcap_ros2'][channel.topic].append(msg)
    return out


def test_the_bag_holds_them_for_both_readers(published, nodes, gear):
    # The simulator holds its exit until the recorder acknowledged every sample, and the
    # recorder drains what it was sent before it closes the bag.
    assert nodes['simulator'].stop() == 0, nodes['simulator'].output()
    assert nodes['recorder'].stop() == 0, nodes['recorder'].output()
    expected = expected_drop(gear)
    decoded = bag_messages(nodes['bag'])
    for decoder, topics in decoded.items():
        for topic, fields in SERIES.items():
            messages = [m for m in topics[topic] if m.drop_id == DROP_ID]
            check_series(messages, fields, expected, f'{decoder} {topic}')


@pytest.mark.parametrize('override, message', [
    ('A_hyd:=-1.0', 'A_hyd: must be > 0, got -1.0'),
    ('tire_model:=bias-ply', 'tire_model: must be one of linear, hertz, hybrid, table'),
    ('metering_pin:=[0.0, 1.0e-5, 0.1]', 'metering_pin: expected pairs'),
    ('lift_model:=honeycomb', 'honeycomb_force: lift_model honeycomb needs it [N]'),
    ('upper_mass:=1490', "parameter upper_mass: Trying to set parameter 'upper_mass' to '1490'"),
    ('gear_file:=no/such/gear.yaml', 'gear_file: no/such/gear.yaml: no such gear config file'),
])
def test_a_bad_gear_key_at_start_up_is_one_line(tmp_path, override, message):
    proc = start_process([sys.executable, '-m', 'lg_ros.nodes.simulator_node', '--ros-args',
                          '-r', '__ns:=/bad_gear', '-p', override], tmp_path / 'simulator.log')
    assert proc.popen.wait(timeout=120) == 2, proc.output()
    lines = [line for line in proc.output().splitlines() if line.strip()]
    assert lines == [lines[-1]] and lines[-1].startswith('simulator_node: error: '), lines
    assert message in lines[-1], lines
