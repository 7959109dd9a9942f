"""The end-to-end run (`pipeline_run`): three node processes, one Optimise goal, one bag.

Checks the issue's acceptance: every topic present; one GearState, TireForce and
StrutStress per sample of every published drop and a DropResult per evaluation; decoded
values equal `simulate_drop` of the same design; the same bag decodes identically with
`mcap` + `mcap-ros2-support`; the Pareto set in the bag is the action's. The timeline holds
the published drops back to back, and the standard topics (WrenchStamped, MarkerArray,
DiagnosticArray) carry the same drops as the lg_interfaces ones.
"""
from __future__ import annotations

import dataclasses
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest
import yaml


SERIES = ('/landing_gear/gear_state', '/landing_gear/tire_force', '/landing_gear/strut_stress')
STANDARD = ('/landing_gear/ground_reaction', '/landing_gear/strut_wrench',
            '/landing_gear/gear_markers', '/diagnostics')
TOPICS = (*SERIES, '/landing_gear/drop_result', '/landing_gear/scm/progress',
          '/landing_gear/scm/pareto', '/landing_gear/run_config', '/clock', *STANDARD)
NS = 1_000_000_000


@pytest.fixture(scope='module')
def bag(pipeline_run):
    """Every message of the bag, decoded by rosbags: topic -> [(log_time, msg)]."""
    from rosbags.highlevel import AnyReader
    messages = defaultdict(list)
    with AnyReader([pipeline_run.bag_dir]) as reader:
        connections = {c.topic: c for c in reader.connections}
        for connection, log_time, raw in reader.messages():
            messages[connection.topic].append(
                (log_time, reader.deserialize(raw, connection.msgtype)))
    return {'connections': connections, 'messages': messages,
            'run_config': yaml.safe_load(messages['/landing_gear/run_config'][-1][1].data)}


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def test_every_topic_is_in_the_bag(bag):
    assert set(TOPICS) <= set(bag['connections'])
    for topic in TOPICS:
        assert bag['messages'][topic], topic


def published_drops(bag) -> dict[str, int]:
    drops = bag['run_config']['drops']
    named = {'conventional_baseline': drops['conventional_baseline'],
             'improved_baseline': drops['improved_baseline']}
    named.update({f'knee {i}': d for i, d in drops['knee'].items()})
    return named


def test_one_message_per_sample_per_published_drop(bag, pipeline_run):
    drops = published_drops(bag)
    assert len(drops) == 2 + len(pipeline_run.result.knee_indices)
    for topic in SERIES:
        per_drop = defaultdict(int)
        for _, msg in bag['messages'][topic]:
            per_drop[msg.drop_id] += 1
        assert dict(per_drop) == {d: 5001 for d in drops.values()}, topic
    print(f'\n{len(drops)} published drops x 5001 samples on each of {len(SERIES)} topics')


def test_a_drop_result_per_evaluation(bag, pipeline_run):
    results = [msg for _, msg in bag['messages']['/landing_gear/drop_result']]
    ids = [r.drop_id for r in results]
    assert len(set(ids)) == len(ids), 'drop ids are unique in a run'
    shares = bag['run_config']['result']['evaluation_shares']
    evaluated = sum(shares.values())
    # Every distinct design SCM evaluated, plus the baseline that normalises the objectives.
    assert evaluated == pipeline_run.result.evaluations + 1
    assert len(results) == evaluated + len(published_drops(bag))
    assert sum(r.ok for r in results) > 0


def test_time_series_equal_simulate_drop(bag):
    from lg_ros.model import gear_params_from_dict, simulate_drop
    config = bag['run_config']
    gear = gear_params_from_dict(config['gear'])
    results = {msg.drop_id: msg for _, msg in bag['messages']['/landing_gear/drop_result']}
    series = {topic: defaultdict(list) for topic in SERIES}
    for topic in SERIES:
        for log_time, msg in bag['messages'][topic]:
            assert log_time == stamp_ns(msg)
            series[topic][msg.drop_id].append(msg)
    for name, drop_id in published_drops(bag).items():
        summary = results[drop_id]
        params = gear if 'baseline' in name else gear.replace(V0=config['gas_volume'])
        expected = simulate_drop(params, design=np.asarray(summary.design),
                                 model=summary.model, tire_model=summary.tire_model)
        np.testing.assert_array_equal(summary.objectives, expected.objectives)
        assert summary.peak_tire_force == expected.metrics['peak_tire_force']
        gear_msgs = sorted(series[SERIES[0]][drop_id], key=stamp_ns)
        tire_msgs = sorted(series[SERIES[1]][drop_id], key=stamp_ns)
        strut_msgs = sorted(series[SERIES[2]][drop_id], key=stamp_ns)
        column = lambda msgs, field: np.array([getattr(m, field) for m in msgs])  # noqa: E731
        checks = {
            'time_in_drop': (gear_msgs, expected.t),
            'fuselage_displacement': (gear_msgs, expected.fuselage_displacement),
            'fuselage_acceleration': (gear_msgs, expected.fuselage_acceleration),
            'stroke': (gear_msgs, expected.stroke),
            'nodal_displacement': (gear_msgs, expected.nodal_displacement),
            'force': (tire_msgs, expected.tire_force),
            'deflection_rate': (tire_msgs, expected.tire_deflection_rate),
            'mean_stress_rod1': (strut_msgs, expected.avg_stress_rod1),
            'strut_force': (strut_msgs, expected.strut_force),
            'stop_force': (strut_msgs, expected.stop_force),
        }
        for field, (msgs, values) in checks.items():
            np.testing.assert_array_equal(column(msgs, field), values, err_msg=f'{name} {field}')
        np.testing.assert_array_equal(
            np.concatenate([column(strut_msgs, 'nodal_stress_rod1'),
                            column(strut_msgs, 'nodal_stress_rod2')], axis=1),
            expected.nodal_stress, err_msg=name)
        # Stamps: touchdown on the run's timeline plus the time in the drop.
        stamps = np.array([stamp_ns(m) for m in gear_msgs])
        np.testing.assert_array_equal(stamps - stamps[0], np.rint(expected.t * 1e9))
        assert stamp_ns(summary) == stamps[0] + round(gear.Tf * 1e9)


def drop_spans(bag) -> dict[int, tuple[int, int]]:
    """drop id -> (first, last) GearState stamp of every published drop."""
    stamps = defaultdict(list)
    for _, msg in bag['messages'][SERIES[0]]:
        stamps[msg.drop_id].append(stamp_ns(msg))
    return {d: (min(s), max(s)) for d, s in stamps.items()}


def test_published_drops_fill_the_timeline(bag):
    """Published drops lie back to back; evaluations take no time; /clock covers it all."""
    log_times = [t for msgs in bag['messages'].values() for t, _ in msgs]
    start, end = min(log_times), max(log_times)
    spans = sorted(drop_spans(bag).values())
    covered = sum(last - first for first, last in spans)
    print(f'\n{len(spans)} published drops cover {covered / NS:.1f} s of the bag\'s '
          f'{(end - start) / NS:.1f} s ({covered / (end - start):.0%}); the first starts '
          f'{(spans[0][0] - start) / NS:.1f} s in')
    assert covered >= 0.5 * (end - start)
    assert spans[0][0] - start <= 2 * NS, 'at 1x a drop shows within seconds'
    gaps = [b[0] - a[1] for a, b in zip(spans, spans[1:])]
    assert all(0 < gap <= 2 * NS for gap in gaps), gaps   # contiguous, never overlapping
    published = set(drop_spans(bag))
    results = [msg for _, msg in bag['messages']['/landing_gear/drop_result']]
    for msg in results:
        if msg.drop_id in published:
            assert stamp_ns(msg) == drop_spans(bag)[msg.drop_id][1]
        else:   # an evaluation: stamped at the head, between the published drops
            assert not any(first < stamp_ns(msg) < last for first, last in spans)
    ids = sorted(m.drop_id for m in results)
    assert ids == sorted(set(ids)), 'drop ids stay unique'
    clock = [t for t, _ in bag['messages']['/clock']]
    assert clock == sorted(clock), '/clock is monotonic'
    assert clock[0] <= start and clock[-1] == end == spans[-1][1]


def _by_stamp(messages) -> dict[int, object]:
    return {stamp_ns(msg): msg for _, msg in messages}


def test_wrenches_equal_the_lg_interfaces_forces(bag):
    tire = _by_stamp(bag['messages'][SERIES[1]])
    strut = _by_stamp(bag['messages'][SERIES[2]])
    for topic, reference, field in (('/landing_gear/ground_reaction', tire, 'force'),
                                    ('/landing_gear/strut_wrench', strut, 'strut_force')):
        wrenches = bag['messages'][topic]
        assert len(wrenches) == len(reference) == len(_by_stamp(wrenches)), topic
        for _, msg in wrenches:
            assert msg.header.frame_id == 'ground'
            force, torque = msg.wrench.force, msg.wrench.torque
            assert force.z == getattr(reference[stamp_ns(msg)], field), topic
            assert force.x == force.y == torque.x == torque.y == torque.z == 0.0
    assert max(t.force for t in tire.values()) > 1e4   # real drops, not zeros


def test_markers_draw_every_published_drop(bag):
    from lg_ros.model import gear_params_from_dict
    from lg_ros.nodes.standard_msgs import FORCE_ARROW, FORCE_SCALE, FUSELAGE, WHEEL
    gear = gear_params_from_dict(bag['run_config']['gear'])
    states = _by_stamp(bag['messages'][SERIES[0]])
    tire = _by_stamp(bag['messages'][SERIES[1]])
    per_drop = defaultdict(int)
    for log_time, array in bag['messages']['/landing_gear/gear_markers']:
        markers = {m.id: m for m in array.markers}
        assert len(markers) == 8 and {m.header.frame_id for m in array.markers} == {'ground'}
        stamp = stamp_ns(array.markers[0])
        assert log_time == stamp, 'logged at its stamp, on the timeline'
        state = states[stamp]   # drawn at an output sample
        per_drop[state.drop_id] += 1
        assert markers[WHEEL].pose.position.z == pytest.approx(
            gear.R_tire - state.nodal_displacement[7], abs=1e-9)
        assert markers[FUSELAGE].pose.position.z > markers[WHEEL].pose.position.z + gear.l2
        arrow = markers[FORCE_ARROW].points
        assert arrow[1].z - arrow[0].z == pytest.approx(
            max(tire[stamp].force * FORCE_SCALE, 1e-3))
    # 50 Hz of simulated time: every 20th of the 5001 samples, first and last included.
    assert dict(per_drop) == {d: 251 for d in published_drops(bag).values()}


def test_every_node_reports_diagnostics(bag):
    statuses = defaultdict(list)
    for _, array in bag['messages']['/diagnostics']:
        for status in array.status:
            statuses[status.name].append(status)
    assert set(statuses) == {'/landing_gear/simulator', '/landing_gear/optimiser',
                             '/landing_gear/recorder'}
    for name, reports in statuses.items():
        values = {kv.key: kv.value for kv in reports[-1].values}
        assert {'queue_depth', 'last_error'} <= set(values), name
        assert any(key.endswith('_per_s') for key in values), name
        assert reports[-1].level == 0, (name, reports[-1].message)
    simulator = {kv.key: kv.value for kv in statuses['/landing_gear/simulator'][-1].values}
    evaluated = sum(bag['run_config']['result']['evaluation_shares'].values())
    assert int(simulator['drops']) == evaluated + len(published_drops(bag))
    optimiser = {kv.key: kv.value for kv in statuses['/landing_gear/optimiser'][-1].values}
    assert optimiser['status'] == 'done'


def test_pareto_set_in_the_bag_is_the_action_result(bag, pipeline_run):
    from lg_ros.nodes.conversions import pareto_arrays
    in_bag = pareto_arrays(bag['messages']['/landing_gear/scm/pareto'][-1][1])
    result = pareto_arrays(pipeline_run.result.pareto)
    assert len(result['designs']) > 0
    for key in ('designs', 'objectives', 'scales', 'knee'):
        np.testing.assert_array_equal(in_bag[key], result[key], err_msg=key)
    assert np.flatnonzero(result['knee']).tolist() == list(pipeline_run.result.knee_indices)
    knee_drops = bag['run_config']['drops']['knee']
    assert sorted(knee_drops) == list(pipeline_run.result.knee_indices)
    progress = [msg for _, msg in bag['messages']['/landing_gear/scm/progress']]
    assert progress[-1].status == 'done'
    assert progress[-1].evaluations == pipeline_run.result.evaluations


def test_progress_names_the_polish_and_the_published_drops(bag):
    """After the cell levels the polish reports its drops against its budget, then the
    full drops are counted as they are published: a consumer tells those counts from
    cells by `stage`."""
    progress = [msg for _, msg in bag['messages']['/landing_gear/scm/progress']]
    stages = [msg.stage for msg in progress]
    assert stages[0] == 'map' and 'polish' in stages and 'drops' in stages, stages
    first, published = stages.index('polish'), stages.index('drops')
    assert set(stages[:first]) == {'map'} and set(stages[first:published]) == {'polish'} \
        and set(stages[published:]) == {'drops'}, stages
    polish = progress[first:published]
    assert len({msg.cells_total for msg in polish}) == 1          # the budget
    done = [msg.cells_done for msg in polish]
    assert done == sorted(done) and done[-1] <= polish[0].cells_total
    assert polish[-1].evaluations - progress[first - 1].evaluations == done[-1]
    drops, n = progress[published:], len(published_drops(bag))
    assert {msg.cells_total for msg in drops} == {n}
    running = [msg.cells_done for msg in drops if msg.status == 'running']
    assert running == list(range(n + 1)), running              # one report per drop
    assert drops[-1].status == 'done' and drops[-1].cells_done == n


def plain(value):
    """A decoded message (rosbags or mcap_ros2) as nested Python values, for comparison."""
    if dataclasses.is_dataclass(value):   # ROS fields are lower case, constants upper case
        return {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)
                if f.name != '__msgtype__' and not f.name.isupper()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [plain(v) for v in value]
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return value.item()
    return value


def plain_like(template, value):
    """`value` (mcap_ros2) shaped like the plain rosbags `template`."""
    if isinstance(template, dict):
        return {k: plain_like(t, getattr(value, k)) for k, t in template.items()}
    if isinstance(template, list):
        return [plain_like(t, v) for t, v in zip(template, value)] + (
            ['length mismatch'] if len(template) != len(value) else [])
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return value.item()
    return value


def test_mcap_ros2_decodes_the_same_bag_identically(bag, pipeline_run):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    mcap_file = next(Path(pipeline_run.bag_dir).glob('*.mcap'))
    decoded = defaultdict(list)
    with open(mcap_file, 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        for channel in summary.channels.values():
            assert 'offered_qos_profiles' in channel.metadata, channel.topic
            assert 'reliability' in channel.metadata['offered_qos_profiles']
            schema = summary.schemas[channel.schema_id]
            assert schema.encoding == 'ros2msg'
            if schema.name.startswith('lg_interfaces/msg/') and 'Header' in schema.data.decode():
                assert 'MSG: std_msgs/Header' in schema.data.decode()  # full concatenated text
        for _, channel, message, ros_msg in reader.iter_decoded_messages(log_time_order=True):
            decoded[channel.topic].append((message.log_time, ros_msg))
    assert set(decoded) == set(bag['messages'])
    for topic, rosbags_msgs in bag['messages'].items():
        ours = sorted(rosbags_msgs, key=lambda x: x[0])
        theirs = sorted(decoded[topic], key=lambda x: x[0])
        assert len(ours) == len(theirs), topic
        assert [t for t, _ in ours] == [t for t, _ in theirs], topic
        step = max(1, len(ours) // 500)  # every message's time; a spread sample's fields
        for (_, a), (_, b) in zip(ours[::step], theirs[::step]):
            expected = plain(a)
            assert plain_like(expected, b) == expected, topic
