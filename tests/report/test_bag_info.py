"""`lg bag info`: what a bag holds, checked against the mcap library's own reading of it."""
from __future__ import annotations

import re
import shutil
from collections import Counter
from pathlib import Path

import pytest
from mcap.reader import make_reader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.metadata import parse_qos
from rosbags.typesys import Stores, get_typestore

from lg_ros.cli import main as lg

TOPIC_LINE = re.compile(r'Topic: (\S+) \| Type: (\S+) \| Count: (\d+) \| '
                        r'Serialization Format: (\S+)$')


def info(capsys, *args: str) -> tuple[int, str, str]:
    code = lg(['bag', 'info', *args])
    out, err = capsys.readouterr()
    return code, out, err


def field(out: str, label: str) -> str:
    return next(line[len(label):].strip() for line in out.splitlines()
                if line.startswith(label))


def profile(history: str, depth: int, reliability: str, durability: str) -> list[dict]:
    """One offered QoS profile as metadata.yaml v9 lists it."""
    never = {'sec': 0, 'nsec': 0}
    return [{'history': history, 'depth': depth, 'reliability': reliability,
             'durability': durability, 'deadline': never, 'lifespan': never,
             'liveliness': 'automatic', 'liveliness_lease_duration': never,
             'avoid_ros_namespace_conventions': False}]


def mcap_contents(path: Path) -> tuple[Counter, dict[str, str], int, int]:
    """Per topic the message count and type, and the first and last log time, read message
    by message with the mcap library (not with rosbags, which lg bag info uses)."""
    counts, types, times = Counter(), {}, []
    with path.open('rb') as stream:
        for schema, channel, message in make_reader(stream).iter_messages():
            counts[channel.topic] += 1
            types[channel.topic] = schema.name
            times.append(message.log_time)
    return counts, types, min(times), max(times)


def test_info_lists_every_topic_with_the_counts_and_span_of_the_mcap(capsys, full_bag: Path
                                                                      ) -> None:
    code, out, err = info(capsys, str(full_bag))
    assert code == 0, err
    counts, types, first, last = mcap_contents(full_bag / f'{full_bag.name}.mcap')
    listed = {m[1]: (m[2], int(m[3]), m[4]) for m in
              (TOPIC_LINE.search(line) for line in out.splitlines()) if m}
    assert listed == {topic: (types[topic], n, 'cdr')
                      for topic, n in counts.items()}
    assert int(field(out, 'Messages:')) == sum(counts.values()) > 1000
    assert field(out, 'Files:') == f'{full_bag.name}.mcap'
    assert field(out, 'Start:').endswith(f'({first // 10**9}.{first % 10**9:09d})')
    assert field(out, 'End:').endswith(f'({last // 10**9}.{last % 10**9:09d})')
    span = last - first
    assert field(out, 'Duration:') == f'{span // 10**9}.{span % 10**9:09d}s'
    size = (full_bag / f'{full_bag.name}.mcap').stat().st_size
    assert field(out, 'Bag size:') in (f'{size / 1024:.1f} KiB', f'{size / 2**20:.1f} MiB')
    assert info(capsys, str(full_bag / f'{full_bag.name}.mcap'))[1] == out   # the file works too


def test_qos_shows_what_each_publisher_offered(capsys, tmp_path: Path) -> None:
    store = get_typestore(Stores.ROS2_KILTED)
    string = store.types['std_msgs/msg/String']
    offered = {'/latched': (profile('keep_last', 6000, 'reliable', 'transient_local'),
                            'reliable, transient_local, keep_last 6000'),
               '/lossy': (profile('keep_all', 0, 'best_effort', 'volatile'),
                          'best_effort, volatile, keep_all')}
    bag = tmp_path / 'qos'
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        for i, (topic, (profiles, _)) in enumerate(offered.items()):
            conn = writer.add_connection(topic, 'std_msgs/msg/String', typestore=store,
                                         offered_qos_profiles=parse_qos(profiles))
            for k in range(3 + i):
                writer.write(conn, 10**9 * (k + 1), store.serialize_cdr(
                    string(data=f'{k}'), 'std_msgs/msg/String'))
        bare = writer.add_connection('/bare', 'std_msgs/msg/String', typestore=store)
        writer.write(bare, 5 * 10**9, store.serialize_cdr(string(data=''), 'std_msgs/msg/String'))
    code, out, err = info(capsys, str(bag), '--qos')
    assert code == 0, err
    lines = out.splitlines()
    for topic, (_, text) in offered.items():
        at = next(i for i, line in enumerate(lines) if f'Topic: {topic} ' in line)
        assert lines[at + 1].strip() == f'offered QoS: {text}'
    at = next(i for i, line in enumerate(lines) if 'Topic: /bare ' in line)
    assert lines[at + 1].strip() == 'offered QoS: none recorded'
    assert field(out, 'Messages:') == '8'
    assert field(out, 'Duration:') == '4.000000000s'
    assert 'offered QoS' not in info(capsys, str(bag))[1]


def test_an_unclosed_bag_is_refused_with_the_repair_named_and_left_as_it_was(
        capsys, full_bag: Path, tmp_path: Path) -> None:
    bag = tmp_path / 'killed'
    shutil.copytree(full_bag, bag)
    mcap = bag / f'{full_bag.name}.mcap'
    data = mcap.read_bytes()
    mcap.write_bytes(data[:len(data) // 2])         # a recorder killed between two flushes
    (bag / 'metadata.yaml').unlink()
    before = mcap.read_bytes()
    code, out, err = info(capsys, str(bag))
    assert code == 2 and not out
    assert f'lg bag repair {bag}' in err and 'not closed' in err, err
    assert mcap.read_bytes() == before and not (bag / 'metadata.yaml').exists()


@pytest.mark.parametrize('what, expected', [('missing', 'no such bag directory'),
                                            ('empty', 'not a rosbag2 MCAP bag')])
def test_a_path_that_is_no_bag_gets_one_line(capsys, tmp_path: Path, what: str,
                                             expected: str) -> None:
    path = tmp_path / what
    if what == 'empty':
        path.mkdir()
    code, out, err = info(capsys, str(path))
    assert code == 2 and not out
    assert err.count('\n') == 1 and expected in err, err
