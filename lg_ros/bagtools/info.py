"""What a bag holds, from its metadata, as `ros2 bag info` prints it.

rosbag2's command line has no wheel, so a bag recorded by lg_ros has no `ros2 bag info`
beside it. summarise_bag reads the bag's metadata.yaml and its MCAP summary through
rosbags (no message is read, so a 100 MB bag takes well under a second) and gives the
files, their size, the time span and, per topic, its type, message count, serialisation
and the QoS its publishers offered.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from rosbags.rosbag2 import Reader, ReaderError

from lg_ros.bagtools.repair import bag_needs_repair
from lg_ros.errors import LgError

NS_PER_S = 1_000_000_000
_LABEL_WIDTH = 19   # 'Topic information: ', where ros2 bag info aligns its values


class BagInfoError(LgError):
    """The path is not a readable rosbag2 bag; the message says why and what to do."""


@dataclass(frozen=True)
class TopicSummary:
    """One topic of a bag."""

    name: str
    msgtype: str
    count: int
    serialization_format: str
    offered_qos: tuple[str, ...]   # one 'reliable, volatile, keep_last 10' per publisher


@dataclass(frozen=True)
class BagSummary:
    """A bag's files, size, time span and topics."""

    path: Path
    files: tuple[str, ...]
    size_bytes: int
    storage_id: str
    ros_distro: str
    start_ns: int
    end_ns: int
    message_count: int
    topics: tuple[TopicSummary, ...]

    @property
    def duration_ns(self) -> int:
        return self.end_ns - self.start_ns

    def lines(self, qos: bool = False) -> list[str]:
        """ros2 bag info's layout; with qos, each topic's offered QoS on lines of its own."""
        def row(label: str, value: str) -> str:
            return f'{label:<{_LABEL_WIDTH}}{value}'

        out = [row('Files:', ', '.join(self.files)),
               row('Bag size:', _size(self.size_bytes)),
               row('Storage id:', self.storage_id),
               row('ROS Distro:', self.ros_distro),
               row('Duration:', f'{_seconds(self.duration_ns)}s'),
               row('Start:', _stamp(self.start_ns)),
               row('End:', _stamp(self.end_ns)),
               row('Messages:', str(self.message_count))]
        label = 'Topic information:'
        for topic in self.topics:
            out.append(row(label, f'Topic: {topic.name} | Type: {topic.msgtype} | Count: '
                                  f'{topic.count} | Serialization Format: '
                                  f'{topic.serialization_format}'))
            label = ''
            if qos:
                out += [row('', f'  offered QoS: {profile}')
                        for profile in topic.offered_qos or ('none recorded',)]
        if not self.topics:
            out.append(row(label, 'none'))
        return out


def summarise_bag(path: Path | str) -> BagSummary:
    """The summary of the bag directory at path (or of the bag holding the .mcap at path).

    Raises BagInfoError for a path that is not a bag, and for a bag left unreadable by a
    killed recorder (naming `lg bag repair`)."""
    path = Path(path)
    if path.is_file() and path.suffix == '.mcap':
        path = path.parent
    if not path.is_dir():
        raise BagInfoError(f'{path}: no such bag directory')
    files = tuple(sorted(p.name for p in path.glob('*.mcap')))
    if not files:
        raise BagInfoError(f'{path}: not a rosbag2 MCAP bag (no .mcap file)')
    damage = bag_needs_repair(path)
    if damage:
        raise BagInfoError(f'{path}: {damage}; `lg bag repair {path}` makes it readable')
    try:
        with Reader(path) as reader:
            return _summary(path, files, reader)
    except ReaderError as exc:
        raise BagInfoError(f'{path}: {exc}') from None


def _summary(path: Path, files: tuple[str, ...], reader: Reader) -> BagSummary:
    topics = tuple(sorted(
        (TopicSummary(c.topic, c.msgtype, c.msgcount, c.ext.serialization_format,
                      tuple(_qos_text(q) for q in c.ext.offered_qos_profiles))
         for c in reader.connections), key=lambda t: t.name))
    return BagSummary(path=path, files=files,
                      size_bytes=sum((path / name).stat().st_size for name in files),
                      storage_id='mcap', ros_distro=reader.ros_distro or '',
                      start_ns=reader.start_time if reader.message_count else 0,
                      # rosbags' end_time is the nanosecond after the last message
                      end_ns=reader.end_time - 1 if reader.message_count else 0,
                      message_count=reader.message_count, topics=topics)


def _qos_text(qos) -> str:
    """'reliable, transient_local, keep_last 6000' of a rosbags Qos record; the history is
    left out where the recording did not know it (DDS does not tell a subscriber)."""
    parts = [qos.reliability.name.lower(), qos.durability.name.lower()]
    history = qos.history.name.lower()
    if history == 'keep_last':
        parts.append(f'keep_last {qos.depth}')
    elif history == 'keep_all':
        parts.append('keep_all')
    return ', '.join(parts)


def _seconds(ns: int) -> str:
    whole, rest = divmod(ns, NS_PER_S)
    return f'{whole}.{rest:09d}'


def _stamp(ns: int) -> str:
    """'Jan  1 1970 00:01:42.000000000 UTC (102.000000000)': the bag's clock, which for a
    run of lg pipeline is the simulated time of /clock."""
    whole, rest = divmod(ns, NS_PER_S)
    date = time.strftime('%b %e %Y %H:%M:%S', time.gmtime(whole))
    return f'{date}.{rest:09d} UTC ({_seconds(ns)})'


def _size(n_bytes: int) -> str:
    if n_bytes < 1024:
        return f'{n_bytes} B'
    value = n_bytes / 1024
    for unit in ('KiB', 'MiB'):
        if value < 1024:
            return f'{value:.1f} {unit}'
        value /= 1024
    return f'{value:.1f} GiB'
