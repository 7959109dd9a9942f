"""recorder_node: a SIGINT mid-drop leaves a bag both readers open; another subsystem's
/diagnostics do not hold the drain open; an existing bag directory is refused before
anything is recorded; its threads run at its nice level and under SCHED_IDLE."""
from __future__ import annotations

import os
import re
import threading
import time
from pathlib import Path

import pytest


def open_with_both_readers(bag_dir: Path) -> dict[str, int]:
    """Message counts per topic; every message decodes with rosbags and with mcap_ros2."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader
    counts: dict[str, int] = {}
    with AnyReader([bag_dir]) as reader:
        for connection, _, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            counts[connection.topic] = counts.get(connection.topic, 0) + 1
    mcap_counts: dict[str, int] = {}
    with open(next(bag_dir.glob('*.mcap')), 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        stats = reader.get_summary().statistics  # present only in a closed, indexed file
        assert stats is not None and stats.message_count == sum(counts.values())
        for _, channel, _, _ in reader.iter_decoded_messages():
            mcap_counts[channel.topic] = mcap_counts.get(channel.topic, 0) + 1
    assert mcap_counts == counts
    return counts


def test_sigint_mid_drop_leaves_a_valid_bag(start_node, ros, tmp_path):
    from lg_interfaces.srv import RunDrop
    from lg_interfaces.msg import GearState
    from lg_ros.nodes.qos import series_qos
    bag_dir = tmp_path / 'interrupted'
    recorder = start_node('recorder_node', '-p', f'output_dir:={bag_dir}',
                          '-p', 'drain_idle:=0.2', '-p', 'drain_timeout:=0.5')
    start_node('simulator_node', '-p', 'min_subscribers:=1', '-p', 'real_time_factor:=0.5')
    seen = []
    watch = ros.node.create_subscription(GearState, '/landing_gear/gear_state',
                                         lambda msg: seen.append(msg.drop_id), series_qos())
    run_drop = ros.client(RunDrop, '/landing_gear/simulator/run_drop')
    while watch.get_publisher_count() < 1:
        time.sleep(0.01)
    replies = []
    caller = threading.Thread(target=lambda: replies.append(
        ros.call(run_drop, RunDrop.Request(publish=True), timeout=120)), daemon=True)
    caller.start()
    # At half real time a drop takes 10 s to publish: interrupt the recorder 1 s after this
    # process first sees it. (Not after N samples seen here: this process's Python executor
    # may lag the stream by seconds on a loaded machine, the recorder's does not.)
    deadline = time.monotonic() + 120
    while not seen:
        assert time.monotonic() < deadline, recorder.output()
        time.sleep(0.01)
    time.sleep(1.0)
    assert recorder.stop() == 0, recorder.output()
    counts = open_with_both_readers(bag_dir)
    assert 0 < counts['/landing_gear/gear_state'] < 5001, counts
    assert (bag_dir / 'metadata.yaml').is_file()
    caller.join(timeout=120)
    ros.node.destroy_subscription(watch)
    assert replies and replies[0].result.ok  # the simulator served on, recorder gone


def stop_beside_a_neighbour(start_node, ros, bag_dir: Path, durability: str, *params: str
                            ) -> tuple[int, str, int]:
    """A recorder (with `params`) stopped while another node of this graph reports on
    /diagnostics at 20 Hz, as other aircraft subsystems would, with `durability`. The
    neighbour starts after the recorder has subscribed to /diagnostics (for its own
    transient-local reports). Returns the recorder's exit code, its log, and how many of
    the neighbour's reports its bag holds."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from support.ros_helpers import wait_for
    recorder = start_node('recorder_node', '-p', f'output_dir:={bag_dir}', *params)
    wait_for(lambda: 'recording /diagnostics' in recorder.output(), 60,
             'the recorder to record /diagnostics')
    qos = QoSProfile(depth=10, durability=getattr(DurabilityPolicy, durability))
    publisher = ros.node.create_publisher(DiagnosticArray, '/diagnostics', qos)
    report = DiagnosticArray(status=[DiagnosticStatus(name='neighbour', message='ok')])
    timer = None
    try:
        wait_for(lambda: publisher.get_subscription_count() > 0, 30,
                 "the recorder's subscription to match the neighbour")
        timer = ros.node.create_timer(0.05, lambda: publisher.publish(report))
        time.sleep(1.5)
        code = recorder.stop(timeout=15.0)
    finally:
        if timer is not None:
            ros.node.destroy_timer(timer)
        ros.node.destroy_publisher(publisher)
    assert open_with_both_readers(bag_dir)['/diagnostics'] > 0
    return code, recorder.output(), neighbour_reports(bag_dir)


def neighbour_reports(bag_dir: Path) -> int:
    from rosbags.highlevel import AnyReader
    with AnyReader([bag_dir]) as reader:
        connections = [c for c in reader.connections if c.topic == '/diagnostics']
        return sum(any(s.name == 'neighbour' for s in reader.deserialize(raw, c.msgtype).status)
                   for c, _, raw in reader.messages(connections=connections))


def drain_seconds(log: str) -> float:
    return float(re.search(r'after draining for ([\d.]+) s', log).group(1))


def test_a_neighbours_diagnostics_are_recorded_and_do_not_hold_the_drain_open(
        start_node, ros, tmp_path):
    """A volatile neighbour (as ROS's diagnostic_updater publishes) appearing after the
    recorder subscribed is recorded; stopped, the recorder takes its reports while it
    drains, but closes its bag once drain_idle passes with nothing else, long before its
    drain_timeout (20 s; the stop escalates after 15 s)."""
    code, log, reports = stop_beside_a_neighbour(start_node, ros, tmp_path / 'bag', 'VOLATILE',
                                                 '-p', 'drain_timeout:=20.0')
    assert code == 0, log
    assert 'drain_timeout' not in log, log
    assert drain_seconds(log) < 5.0, log
    assert reports > 10, reports      # 20 Hz for over a second


def test_a_topic_that_never_goes_quiet_drains_until_drain_timeout(start_node, ros, tmp_path):
    """The control: with /diagnostics not among the periodic topics, a transient-local
    neighbour's reports (which match either way) hold the drain open to its drain_timeout
    (3 s), and the recorder says which topic did."""
    code, log, reports = stop_beside_a_neighbour(
        start_node, ros, tmp_path / 'bag', 'TRANSIENT_LOCAL', '-p', 'drain_timeout:=3.0',
        '-p', "periodic_topics:=['/clock']")
    assert code == 0, log
    assert 'drain_timeout (3 s) reached while /diagnostics still brought messages' in log, log
    assert drain_seconds(log) >= 3.0, log
    assert reports > 10, reports


def test_a_later_publisher_the_subscription_cannot_match_is_named(start_node, ros, tmp_path):
    """The recording asks what a topic's first publishers offered (reliable here); a
    best-effort publisher that comes later is never matched by DDS, and the recorder says
    so rather than leave its messages silently out of the bag."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String
    from support.ros_helpers import wait_for
    topic = '/landing_gear/neighbour_status'
    first = ros.node.create_publisher(String, topic, QoSProfile(depth=10))
    later = None
    try:
        recorder = start_node('recorder_node', '-p', f'output_dir:={tmp_path / "bag"}')
        wait_for(lambda: f'recording {topic}' in recorder.output(), 60,
                 f'the recorder to record {topic}')
        later = ros.node.create_publisher(String, topic, QoSProfile(
            depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
        wait_for(lambda: 'not recording' in recorder.output(), 30,
                 'the recorder to name the publisher it cannot match')
    finally:
        for publisher in (first, later):
            if publisher is not None:
                ros.node.destroy_publisher(publisher)
    line = next(x for x in recorder.output().splitlines() if 'not recording' in x)
    assert f'not recording {topic} from /{ros.node.get_name()}' in line, line
    assert 'offers best effort and the subscription asks reliable' in line, line
    assert recorder.stop() == 0, recorder.output()


def test_existing_output_directory_is_refused(start_node, tmp_path):
    existing = tmp_path / 'taken'
    existing.mkdir()
    (existing / 'keep.txt').write_text('not a bag')
    recorder = start_node('recorder_node', '-p', f'output_dir:={existing}')
    assert recorder.popen.wait(timeout=60) == 2
    assert 'exists already; refusing to overwrite' in recorder.output()
    assert sorted(p.name for p in existing.iterdir()) == ['keep.txt']


@pytest.mark.parametrize('name', ['', 'relative'])
def test_bag_path_from_run_name(start_node, tmp_path, name):
    """bags_dir/run_name is the bag; with no run_name a dated one is made up."""
    bags = tmp_path / 'bags'
    args = ['-p', f'bags_dir:={bags}'] + (['-p', f'run_name:={name}'] if name else [])
    recorder = start_node('recorder_node', *args)
    deadline = time.monotonic() + 60
    while not bags.exists() or not any(bags.iterdir()):
        assert time.monotonic() < deadline, recorder.output()
        time.sleep(0.05)
    assert recorder.stop() == 0
    (bag,) = bags.iterdir()
    assert bag.name == name if name else bag.name.startswith('run-')
    assert set(open_with_both_readers(bag)) <= {'/diagnostics'}   # its own reports at most


@pytest.mark.parametrize('nice,idle', [(None, None), (0, False), (4, None)])
def test_the_recorder_runs_every_thread_at_its_priority(start_node, tmp_path, nice, idle):
    """Default nice 10 under SCHED_IDLE: every thread, DDS's included (started before
    parameters are read)."""
    args = ['-p', f'output_dir:={tmp_path / "bag"}']
    args += [] if nice is None else ['-p', f'nice:={nice}']
    args += [] if idle is None else ['-p', f'idle_priority:={str(idle).lower()}']
    recorder = start_node('recorder_node', *args)
    deadline = time.monotonic() + 60
    while not (tmp_path / 'bag').exists():
        assert time.monotonic() < deadline, recorder.output()
        time.sleep(0.05)
    base = os.getpriority(os.PRIO_PROCESS, 0)
    tasks = [int(t.name) for t in Path(f'/proc/{recorder.pid}/task').iterdir()]
    assert len(tasks) > 3                   # the DDS threads are there
    assert {os.getpriority(os.PRIO_PROCESS, t) for t in tasks} == {
        min(19, base + (10 if nice is None else nice))}
    assert {os.sched_getscheduler(t) for t in tasks} == {
        os.SCHED_OTHER if idle is False else os.SCHED_IDLE}
    assert recorder.stop() == 0


def test_a_bad_nice_level_is_refused(start_node, tmp_path):
    recorder = start_node('recorder_node', '-p', f'output_dir:={tmp_path / "bag"}',
                          '-p', 'nice:=25')
    assert recorder.popen.wait(timeout=60) == 2
    assert 'nice' in recorder.output() and 'from 0 to 19' in recorder.output()
    assert not (tmp_path / 'bag').exists()
