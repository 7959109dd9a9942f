"""The recorder's faults: SIGKILL mid-drop (repair recovers every flushed message), a bag
directory it cannot write (a clear error before anything is recorded), and the disk
running out mid-recording (a clean stop while there is room, a repairable bag when the
OS refuses a write)."""
from __future__ import annotations

import os
import resource
import shutil
import time
from pathlib import Path

import pytest

from support.ros_helpers import (NodeProcess, private_domain_id, rclpy_context, ros_env,
                                 start_python_node, wait_for)

from lg_ros.bagtools import Salvage, salvage_records
from lg_ros.cli import main as lg

pytestmark = [pytest.mark.timeout(300), pytest.mark.heavy]
FLUSH_INTERVAL = 0.2   # [s] recorder flush_interval in these tests
DELIVERY_SLACK = 0.5   # [s] how far the recorder's intake may lag behind what is published
SAMPLES = 5001         # one 5 s drop at 1 kHz, t = 0 included
# the standard-type series of a drop: WrenchStamped per sample, MarkerArray at 50 Hz
STANDARD_SERIES = {'ground_reaction': SAMPLES, 'strut_wrench': SAMPLES, 'gear_markers': 251}


def gear_states_on_disk(bag: Path, drop_id: int) -> int:
    """GearState messages of drop `drop_id` in the bag's file right now (read-only)."""
    mcap = next(bag.glob('*.mcap'), None)
    if mcap is None:
        return 0
    copy = bag.parent / 'peek.mcap'
    shutil.copyfile(mcap, copy)     # the writer keeps appending; read a snapshot
    salvage = Salvage(copy)
    count = 0
    for record in salvage_records(copy, salvage):
        channel = salvage.channels.get(getattr(record, 'channel_id', -1))
        if channel is not None and channel.topic == '/landing_gear/gear_state':
            # CDR: encapsulation, header (sec, nanosec, frame_id), then drop_id (uint32)
            data = record.data
            frame_len = int.from_bytes(data[12:16], 'little')
            offset = 16 + frame_len
            offset += -offset % 4
            count += int.from_bytes(data[offset:offset + 4], 'little') == drop_id
    return count


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def test_recorder_killed_mid_drop_then_repaired(tmp_path: Path) -> None:
    """Everything stamped up to one flush_interval before the kill is in the repaired bag,
    and drop 2 there is a gapless prefix. The stamp at the kill is the newest /clock this
    process had received (a lower bound of what was published: drops are paced at real
    time, and /clock, a light 100 Hz stream, advances with them)."""
    from lg_interfaces.srv import RunDrop
    from rclpy.qos import qos_profile_sensor_data
    from rosbags.highlevel import AnyReader
    from rosgraph_msgs.msg import Clock

    domain = private_domain_id()
    env = ros_env(domain)
    bag = tmp_path / 'killed_bag'
    # Paced at real time, a drop takes 5 s to publish, so the kill lands inside drop 2
    # (unpaced, a quiet machine publishes all of it before the test sees it on disk).
    sim = start_python_node('lg_ros.nodes.simulator_node',
                            ['--ros-args', '-p', 'min_subscribers:=1', '-p', 'real_time_factor:=1.0'],
                            env, tmp_path / 'sim.log')
    recorder = start_python_node('lg_ros.nodes.recorder_node',
                                 ['--ros-args', '-p', f'output_dir:={bag}',
                                  '-p', f'flush_interval:={FLUSH_INTERVAL}'], env,
                                 tmp_path / 'recorder.log')
    try:
        with rclpy_context(domain) as (context, executor):
            import rclpy
            node = rclpy.create_node('recorder_fault', context=context)
            executor.add_node(node)
            clock: list[tuple[float, int]] = []     # (monotonic time here, /clock)
            node.create_subscription(
                Clock, '/clock', lambda m: clock.append(
                    (time.monotonic(), m.clock.sec * 1_000_000_000 + m.clock.nanosec)),
                qos_profile_sensor_data)
            run_drop = node.create_client(RunDrop, '/landing_gear/simulator/run_drop')
            assert run_drop.wait_for_service(timeout_sec=60), sim.output()
            wait_for(lambda: all(f'recording /landing_gear/{topic}' in recorder.output()
                                 for topic in ('strut_stress', *STANDARD_SERIES)), 60,
                     'the recorder to subscribe\n' + recorder.output())

            def drop(drop_id: int):
                future = run_drop.call_async(RunDrop.Request(publish=True, drop_id=drop_id))
                return future

            first = drop(1)
            wait_for(first.done, 120, 'drop 1')
            assert first.result().result.ok
            # Drop 1 is flushed to disk once all its samples are in the file.
            wait_for(lambda: gear_states_on_disk(bag, 1) == SAMPLES, 60, 'drop 1 on disk')
            second = drop(2)
            # Killed 1.5 s (of 5) into drop 2, as the recorder's own file shows.
            wait_for(lambda: gear_states_on_disk(bag, 2) > 1500, 60, 'drop 2 streaming',
                     poll=0.02)
            recorder.kill()                   # mid-drop: drop 2 is still being published
            killed_at = time.monotonic()
            newest = max((s for t, s in clock if t <= killed_at), default=0)
            wait_for(second.done, 120, 'drop 2')
            node.destroy_node()
    finally:
        sim.stop()
        recorder.stop()
    assert not (bag / 'metadata.yaml').exists()

    assert lg(['bag', 'repair', str(bag)]) == 0
    per_drop = {}
    drop2_stamps = []
    standard = []   # (topic, log time) of the standard-type series, which carry no drop id
    with AnyReader([bag]) as reader:
        topics = {c.topic for c in reader.connections}
        assert {'/landing_gear/gear_state', '/landing_gear/tire_force',
                '/landing_gear/strut_stress', '/landing_gear/drop_result'} <= topics
        for conn, log_time, raw in reader.messages():
            if conn.topic.rsplit('/', 1)[-1] in STANDARD_SERIES:
                standard.append((conn.topic, log_time))
            elif conn.topic not in ('/clock', '/diagnostics'):
                msg = reader.deserialize(raw, conn.msgtype)
                key = (conn.topic, msg.drop_id)
                per_drop[key] = per_drop.get(key, 0) + 1
                if key == ('/landing_gear/gear_state', 2):
                    drop2_stamps.append(stamp_ns(msg))
                if key == ('/landing_gear/drop_result', 1):
                    drop_1_end = log_time
    for topic in ('gear_state', 'tire_force', 'strut_stress'):
        assert per_drop[(f'/landing_gear/{topic}', 1)] == SAMPLES   # flushed: all of it
        assert per_drop.get((f'/landing_gear/{topic}', 2), 0) < SAMPLES
    assert per_drop[('/landing_gear/drop_result', 1)] == 1
    for topic, whole in STANDARD_SERIES.items():   # drop 1's standard series: all of it too
        assert sum(t == f'/landing_gear/{topic}' and at <= drop_1_end
                   for t, at in standard) == whole, topic
    # Drop 2's samples are stamped start + k ms (1 kHz); the recorder's file showed >1500.
    start = min(drop2_stamps)
    assert sorted(drop2_stamps) == [start + k * 1_000_000 for k in range(len(drop2_stamps))]
    # The flush-interval guarantee, on the recorder itself: every sample stamped up to one
    # flush_interval (plus the recorder's delivery slack) before the kill is in the bag.
    cutoff = newest - int((FLUSH_INTERVAL + DELIVERY_SLACK) * 1e9)
    promised = (cutoff - start) // 1_000_000 + 1
    assert promised > 500, (newest, start)
    assert len(drop2_stamps) >= promised, (len(drop2_stamps), promised)


def test_unwritable_bag_directory_is_refused_before_recording(tmp_path: Path) -> None:
    domain = private_domain_id()
    blocker = tmp_path / 'not_a_directory'
    blocker.write_text('a file where the bags directory should be')
    recorder = start_python_node('lg_ros.nodes.recorder_node',
                                 ['--ros-args', '-p', f'bags_dir:={blocker}/bags', '-p', 'run_name:=r'],
                                 ros_env(domain), tmp_path / 'recorder.log')
    assert recorder.popen.wait(timeout=60) == 2
    errors = [line for line in recorder.output().splitlines() if 'error' in line]
    assert len(errors) == 1 and 'cannot create bag' in errors[0], recorder.output()
    assert 'Traceback' not in recorder.output()


def test_disk_full_is_refused_before_recording(tmp_path: Path) -> None:
    free_mib = shutil.disk_usage(tmp_path).free / 2**20
    domain = private_domain_id()
    recorder = start_python_node('lg_ros.nodes.recorder_node',
                                 ['--ros-args', '-p', f'output_dir:={tmp_path / "bag"}',
                                  '-p', f'min_free_mb:={free_mib * 2 + 1024:.1f}'],
                                 ros_env(domain), tmp_path / 'recorder.log')
    assert recorder.popen.wait(timeout=60) == 2
    assert 'MiB free' in recorder.output() and 'Traceback' not in recorder.output()
    assert not (tmp_path / 'bag').exists()


def stream_gear_states(domain: int, recorder: NodeProcess, limit: int,
                       during=lambda sent: None) -> int:
    """Publish GearStates numbered 0, 1, ... to the recorder until it exits; return the count."""
    from lg_interfaces.msg import GearState

    from lg_ros.nodes.qos import series_qos
    with rclpy_context(domain) as (context, executor):
        import rclpy
        node = rclpy.create_node('disk_filler', context=context)
        executor.add_node(node)
        pub = node.create_publisher(GearState, '/landing_gear/gear_state', series_qos())
        wait_for(lambda: pub.get_subscription_count() >= 1, 60,
                 'the recorder to subscribe\n' + recorder.output())
        sent = 0
        while recorder.alive() and sent < limit:
            msg = GearState(drop_id=sent, nodal_displacement=[1e-3 * sent] * 8)
            msg.header.stamp.sec = sent
            pub.publish(msg)
            sent += 1
            during(sent)
            if sent % 200 == 0:
                time.sleep(0.02)   # ~10k msg/s: the recorder keeps up, the test stays short
        wait_for(lambda: not recorder.alive(), 60, 'the recorder to stop\n' + recorder.output())
        node.destroy_node()
    return sent


def recorded_drop_ids(bag: Path) -> list[int]:
    from rosbags.highlevel import AnyReader
    with AnyReader([bag]) as reader:
        return [reader.deserialize(raw, conn.msgtype).drop_id
                for conn, _, raw in reader.messages() if conn.topic == '/landing_gear/gear_state']


def test_disk_running_low_mid_recording_closes_the_bag_whole(tmp_path: Path) -> None:
    """Free space falls under min_free_mb while recording: the recorder closes the bag, which
    reads without repair, and exits 1 saying why."""
    free_mib = shutil.disk_usage(tmp_path).free / 2**20
    if free_mib < 2048:
        pytest.skip(f'needs 2 GiB free to take 600 MiB of it away, has {free_mib:.0f} MiB')
    domain = private_domain_id()
    bag = tmp_path / 'bag'
    recorder = start_python_node('lg_ros.nodes.recorder_node',
                                 ['--ros-args', '-p', f'output_dir:={bag}',
                                  '-p', f'flush_interval:={FLUSH_INTERVAL}',
                                  '-p', f'min_free_mb:={free_mib - 300:.1f}'],
                                 ros_env(domain), tmp_path / 'recorder.log')
    filler = tmp_path / 'filler'

    def fill_the_disk(sent: int) -> None:
        if sent == 2000:   # well into the recording: 600 MiB of the 300 MiB margin go
            with filler.open('wb') as f:
                os.posix_fallocate(f.fileno(), 0, 600 * 2**20)

    try:
        sent = stream_gear_states(domain, recorder, 200_000, fill_the_disk)
    finally:
        recorder.stop()
        filler.unlink(missing_ok=True)
    log = recorder.output()
    assert recorder.returncode == 1, log
    assert 'recording stopped: only' in log and 'is closed and readable' in log, log
    assert 'Traceback' not in log
    assert (bag / 'metadata.yaml').is_file()
    ids = recorded_drop_ids(bag)
    assert 0 < len(ids) < sent and ids == list(range(len(ids)))   # a prefix, no gaps


def test_a_write_the_os_refuses_stops_the_recorder_and_the_bag_repairs(tmp_path: Path) -> None:
    """RLIMIT_FSIZE makes the recorder's writes past 4 MiB fail (EFBIG), as a full disk
    fails them (ENOSPC): one clear error, exit 1, and `lg bag repair` recovers a gapless
    prefix of what was sent."""
    limit = 4 * 2**20
    domain = private_domain_id()
    bag = tmp_path / 'bag'
    recorder = start_python_node(
        'lg_ros.nodes.recorder_node',
        ['--ros-args', '-p', f'output_dir:={bag}', '-p', f'flush_interval:={FLUSH_INTERVAL}'],
        ros_env(domain), tmp_path / 'recorder.log',
        preexec_fn=lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit)))
    try:
        sent = stream_gear_states(domain, recorder, 200_000)
    finally:
        recorder.stop()
    log = recorder.output()
    assert recorder.returncode == 1, log
    errors = [line for line in log.splitlines() if '[ERROR]' in line]
    assert len(errors) == 1 and 'File too large' in errors[0], log
    assert f'lg bag repair {bag}' in errors[0] and 'Traceback' not in log
    assert not (bag / 'metadata.yaml').exists()
    assert lg(['bag', 'repair', str(bag)]) == 0
    ids = recorded_drop_ids(bag)
    assert 0 < len(ids) < sent and ids == list(range(len(ids)))
