"""recorder_node: record the run's topics into a rosbag2 directory (metadata.yaml + .mcap).

Topics are discovered while the run goes on and subscribed to raw, with a QoS that
matches what their publishers offer; the offered profiles go into each MCAP channel.
The log time of a message is its header stamp (simulated time, read straight from the
CDR bytes; for an array of stamped messages such as a MarkerArray, its first element's),
or for messages without one the node's receive time (sim time when `use_sim_time` is set).
SIGINT/SIGTERM drain what is still in flight (the periodic topics, /clock and /diagnostics,
are recorded meanwhile but do not keep it going), then close the bag with its index and
summary; a periodic flush bounds what a SIGKILL can cost. Its health (messages/s, messages
not yet flushed, last error) goes to /diagnostics.
"""
from __future__ import annotations

import importlib
import os
import re
import struct
import time
from dataclasses import dataclass, fields
from pathlib import Path

from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from lg_ros.bagtools.space import check_free_space
from lg_ros.bagtools.typestore import (UnknownTypeError, bag_typestore, ensure_type,
                                       has_leading_stamp)
from lg_ros.errors import ConfigError
from lg_ros.nodes.diagnostics import ERROR, OK, Health, NodeDiagnostics, Rate
from lg_ros.nodes.parameters import (Param, check, declare, finite_non_negative,
                                     finite_positive, on_set)
from lg_ros.nodes.qos import recording_qos, refused_offer, to_rosbags_qos
from lg_ros.nodes.runner import run_node
from lg_ros.runs import default_run_name

_STAMP = {0: struct.Struct('>iI'), 1: struct.Struct('<iI')}  # encapsulation byte 1: 0 BE, 1 LE


def topic_pattern(pattern: str, namespace: str) -> re.Pattern:
    """A topic glob as a regex: '**' spans levels, '*' one level; relative = in namespace."""
    if not pattern.startswith('/'):
        pattern = f'{namespace.rstrip("/")}/{pattern}'
    regex = ''.join('.*' if part == '**' else '[^/]*' if part == '*' else re.escape(part)
                    for part in re.split(r'(\*\*|\*)', pattern))
    return re.compile(f'^{regex}$')


def stamp_ns(data: bytes, offset: int = 4) -> int:
    """The Time at `offset` (header.stamp or Clock.clock) of a CDR message, in ns."""
    sec, nanosec = _STAMP[data[1] & 1].unpack_from(data, offset)
    return max(0, sec * 1_000_000_000 + nanosec)


def stamp_offset(store, msgtype: str) -> int | None:
    """Where a message's stamp sits in its CDR, or None when it has none.

    After the 4-byte encapsulation header when the message starts with a Header or a Time;
    after that and a sequence length when it starts with a sequence of such messages (a
    MarkerArray: its first marker's stamp, if it has a marker).
    """
    from rosbags.interfaces import Nodetype
    if has_leading_stamp(store, msgtype):
        return 4
    _, fields = store.fielddefs[msgtype]
    if fields:
        _, (kind, detail) = fields[0]
        if (kind == Nodetype.SEQUENCE and detail[0][0] == Nodetype.NAME
                and has_leading_stamp(store, detail[0][1])):
            return 8
    return None


def lower_priority(increment: int, idle: bool) -> None:
    """Add `increment` to the niceness of every thread of this process and, with `idle`,
    put them under SCHED_IDLE (DDS started its threads before any parameter could be read;
    threads started later inherit both).

    Everything the recorder takes waits for it in reliable KEEP_ALL queues, so it can lag
    behind without losing a message. A simulator beside it cannot: its batch runs on every
    core, and a core taken by the recorder for a moment holds up the whole batch. Lower
    priority lets the recorder catch up in the gaps instead (the optimiser's turn). Even at
    nice 10 a recorder thread woken by a message takes the core from a drop at once;
    SCHED_IDLE threads never preempt, and run where a core would otherwise idle.
    """
    for task in Path('/proc/self/task').iterdir():
        tid = int(task.name)
        try:
            if increment > 0:
                os.setpriority(os.PRIO_PROCESS, tid,
                               os.getpriority(os.PRIO_PROCESS, tid) + increment)
            if idle:
                os.sched_setscheduler(tid, os.SCHED_IDLE, os.sched_param(0))
        except OSError:   # a thread that has just ended (ProcessLookupError)
            pass


def _sequence_is_empty(data: bytes) -> bool:
    return int.from_bytes(data[4:8], 'little' if data[1] & 1 else 'big') == 0


PARAMS = [
    Param('run_name', '', "bag directory name; '' = run-<date-time>", read_only=True),
    Param('bags_dir', 'bags', 'parent directory of the run bags', read_only=True),
    Param('output_dir', '', 'explicit bag directory; overrides the two above', read_only=True),
    Param('topics', ['**', '/clock', '/diagnostics'],
          'globs; relative ones are in the node namespace',
          read_only=True),
    Param('include_hidden', False, 'record hidden topics (action internals)', read_only=True),
    Param('discovery_period', 0.5, '[s] how often new topics are looked for'),
    Param('flush_interval', 1.0, '[s] chunk flush period: SIGKILL loses at most this; 0 = off'),
    Param('drain_idle', 0.5, '[s] on stop: drain until only periodic topics bring messages '
          'for this long'),
    Param('drain_timeout', 30.0, '[s] on stop: drain at most this long'),
    Param('periodic_topics', ['/clock', '/diagnostics'],
          'globs of topics that tick for as long as a node runs: subscribed volatile, and '
          'they do not hold the drain open', read_only=True),
    Param('min_free_mb', 100.0, '[MiB] less free disk: refuse to start, or stop'),
    Param('nice', 10, 'CPU niceness added to the whole process; 0 = as started',
          read_only=True),
    Param('idle_priority', True, 'run under SCHED_IDLE: only on cores nothing else wants',
          read_only=True),
]


@dataclass(frozen=True)
class RecorderSettings:
    """What the runtime parameters set, validated; timers follow a change at once."""
    discovery_period: float   # [s]
    flush_interval: float     # [s], 0 = no periodic flush
    drain_idle: float         # [s]
    drain_timeout: float      # [s]
    min_free_mb: float        # [MiB]

    @classmethod
    def from_parameters(cls, values: dict) -> 'RecorderSettings':
        check(values, [('discovery_period', finite_positive, 'a time > 0'),
                       *((name, finite_non_negative, 'a finite value >= 0') for name in
                         ('flush_interval', 'drain_idle', 'drain_timeout', 'min_free_mb'))])
        return cls(**{f.name: float(values[f.name]) for f in fields(cls)})

    @property
    def min_free_bytes(self) -> int:
        return int(self.min_free_mb * 2**20)


class RecorderNode(Node):

    def __init__(self, *, context=None) -> None:
        """`context`: an rclpy context other than the default one (tests, several nodes)."""
        super().__init__('recorder', namespace='/landing_gear', context=context)
        values = declare(self, PARAMS)
        self.settings = RecorderSettings.from_parameters(values)
        check(values, [('nice', lambda v: 0 <= v <= 19, 'an increment from 0 to 19')])
        lower_priority(int(values['nice']), idle=bool(values['idle_priority']))
        self.run_name = values['run_name'] or default_run_name()
        self.path = Path(values['output_dir'] or Path(values['bags_dir']) / self.run_name)
        self.patterns = [topic_pattern(t, self.get_namespace()) for t in values['topics']]
        self.include_hidden = bool(values['include_hidden'])
        self.periodic = [topic_pattern(t, self.get_namespace())
                         for t in values['periodic_topics']]
        self.writer = self._open_writer(self.path)
        self.typestore = bag_typestore()
        self.subscriptions_by_topic: dict[str, object] = {}
        self.skipped: set[str] = set()
        self.publisher_counts: dict[str, int] = {}   # ... of the recorded topics, last seen
        self.refused: set[tuple[str, bytes]] = set()  # (topic, publisher gid) warned of
        self.counts: dict[str, int] = {}
        self.written = Rate()        # messages written, for /diagnostics
        self.unflushed = 0           # ... of them since the last flush
        self.last_error = ''
        self.last_receive = time.monotonic()
        self.last_drain_topic = ''   # ... and the topic it came on
        self.finished = False   # True ends the spin (lg_ros.nodes.runner), with exit_code
        self.exit_code = 0
        # Wall-clock timers: with use_sim_time the ROS clock stands still until /clock starts.
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.discovery_timer = self.create_timer(self.settings.discovery_period, self.discover,
                                                 clock=steady)
        flush_interval = self.settings.flush_interval
        self.flush_timer = self.create_timer(flush_interval or 1.0, self.flush, clock=steady,
                                             autostart=flush_interval > 0)
        on_set(self, PARAMS, self._apply)
        self.diagnostics = NodeDiagnostics(self, self._health)
        self.get_logger().info(f'recording {", ".join(values["topics"])} to {self.path}')
        self.discover()

    def _apply(self, values: dict) -> None:
        """A parameter set: the timers take the new periods from now."""
        settings = RecorderSettings.from_parameters(values)
        self.discovery_timer.timer_period_ns = round(settings.discovery_period * 1e9)
        self.discovery_timer.reset()
        if settings.flush_interval > 0:
            self.flush_timer.timer_period_ns = round(settings.flush_interval * 1e9)
            self.flush_timer.reset()
        else:
            self.flush_timer.cancel()
        self.settings = settings

    def _open_writer(self, path: Path):
        from rosbags.rosbag2 import StoragePlugin, Writer, WriterError
        if path.exists():
            raise ConfigError(f'bag directory {path} exists already; refusing to overwrite it '
                              '(choose another run_name or output_dir)')
        parent = path.parent
        check_free_space(parent, self.settings.min_free_bytes)  # a full disk fails now
        try:
            parent.mkdir(parents=True, exist_ok=True)
            writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
            writer.set_custom_data('lg_ros.run_name', self.run_name)
            writer.open()
        except (OSError, WriterError) as exc:
            raise ConfigError(f'cannot create bag {path}: {exc}') from None
        return writer

    def _wanted(self, topic: str) -> bool:
        if not self.include_hidden and any(part.startswith('_') for part in topic.split('/')):
            return False
        return any(p.match(topic) for p in self.patterns)

    def discover(self) -> None:
        """Subscribe to every wanted topic that has a publisher and is not recorded yet."""
        if self.writer is None:
            return
        for topic, types in self.get_topic_names_and_types():
            if topic in self.subscriptions_by_topic:
                self._check_new_publishers(topic)
                continue
            if topic in self.skipped:
                continue
            if not self._wanted(topic):
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            if not publishers:
                continue  # a subscription alone: nothing to record, and no QoS to match yet
            if len(types) != 1:
                self._skip(topic, f'it has several types {types}')
                continue
            self._subscribe(topic, types[0], publishers)

    def _check_new_publishers(self, topic: str) -> None:
        """Warn of a publisher that came after the subscription and offers less than it
        asks (the subscription asks what the first publishers offered): DDS never matches
        it, so none of its messages are recorded. rosbag2 warns the same way."""
        count = self.count_publishers(topic)
        if count == self.publisher_counts.get(topic):
            return
        self.publisher_counts[topic] = count
        asked = self.subscriptions_by_topic[topic].qos_profile
        for info in self.get_publishers_info_by_topic(topic):
            why = refused_offer(asked, info.qos_profile)
            key = (topic, bytes(info.endpoint_gid))
            if why and key not in self.refused:
                self.refused.add(key)
                node = f'{info.node_namespace.rstrip("/")}/{info.node_name}'
                self.last_error = (f'not recording {topic} from {node}: {why}; a recorder '
                                   'started after that publisher records both')
                self.get_logger().warning(self.last_error)

    def _subscribe(self, topic: str, msgtype: str, publishers: list) -> None:
        try:
            ensure_type(self.typestore, msgtype)
            msg_class = message_class(msgtype)
        except (UnknownTypeError, ImportError, AttributeError) as exc:
            self._skip(topic, str(exc))
            return
        offered = [info.qos_profile for info in publishers]
        periodic = any(p.match(topic) for p in self.periodic)
        type_hash = _rihs01(publishers[0]) or self.typestore.hash_rihs01(msgtype)
        msgdef, _ = self.typestore.generate_msgdef(msgtype, ros_version=2)
        connection = self.writer.add_connection(
            topic, msgtype, msgdef=msgdef, rihs01=type_hash,
            offered_qos_profiles=[to_rosbags_qos(q) for q in offered])
        offset = stamp_offset(self.typestore, msgtype)
        self.counts[topic] = 0
        self.publisher_counts[topic] = len(publishers)

        def record(data: bytes) -> None:
            if self.writer is None:
                return
            if offset is None or (offset == 8 and _sequence_is_empty(data)):
                log_time = self.get_clock().now().nanoseconds
            else:
                log_time = stamp_ns(data, offset)
            try:
                self.writer.write(connection, log_time, data)
            except OSError as exc:
                self._write_failed(exc)
                return
            self.counts[topic] += 1
            self.written.add()
            self.unflushed += 1
            if not periodic:
                self.last_receive, self.last_drain_topic = time.monotonic(), topic

        self.subscriptions_by_topic[topic] = self.create_subscription(
            msg_class, topic, record, recording_qos(offered, volatile=periodic), raw=True)
        self.get_logger().info(f'recording {topic} [{msgtype}]')

    def _skip(self, topic: str, why: str) -> None:
        self.skipped.add(topic)
        self.last_error = f'not recording {topic}: {why}'
        self.get_logger().warning(f'not recording {topic}: {why}')

    def flush(self) -> None:
        """Hand the pending chunk to the OS; close the bag first if the disk runs low, so it
        ends whole instead of cut off mid-record when the disk is full."""
        if self.writer is None:
            return
        from lg_ros.bagtools import flush_writer
        try:
            check_free_space(self.path, self.settings.min_free_bytes)
        except ConfigError as exc:
            self._stop_recording(str(exc))
            return
        try:
            flush_writer(self.writer)
        except OSError as exc:
            self._write_failed(exc)
            return
        self.unflushed = 0

    def _stop_recording(self, why: str) -> None:
        writer, self.writer = self.writer, None
        try:
            writer.close()
        except OSError as exc:
            self._write_failed(exc)
            return
        self.last_error = f'recording stopped: {why}'
        self.get_logger().error(f'recording stopped: {why}. {self.path} is closed and readable '
                                f'({sum(self.counts.values())} messages)')
        self.finished, self.exit_code = True, 1

    def _write_failed(self, exc: OSError) -> None:
        """A write the OS refused (disk full, quota, I/O error): stop, keep what is on disk."""
        self.writer = None   # closing would write again; the file stays as the OS left it
        self.last_error = f'cannot write {self.path}: {exc.strerror or exc}'
        self.get_logger().error(
            f'cannot write {self.path}: {exc.strerror or exc}; recording stopped. Everything '
            f'up to the last flush is on disk: `lg bag repair {self.path}` makes it readable')
        self.finished, self.exit_code = True, 1

    def _health(self) -> Health:
        recording = self.writer is not None
        return Health(
            level=ERROR if self.exit_code else OK,
            message=(f'recording {len(self.counts)} topics to {self.path}' if recording
                     else self.last_error or 'closed'),
            values={'messages': self.written.count, 'messages_per_s': self.written.per_second(),
                    'topics': len(self.counts), 'queue_depth': self.unflushed,
                    'bag': str(self.path), 'last_error': self.last_error})

    def on_shutdown(self, executor) -> None:
        """Take what is still queued (until no topic but the periodic ones has brought a
        message for drain_idle), then close the bag. The heartbeat goes on while it drains:
        a slow drain is not a hang. The periodic topics are still recorded while it lasts,
        but every node reports on /diagnostics (the recorder too) for as long as it runs,
        so with them the drain would end only at drain_timeout."""
        if self.writer is None:   # stopped already, and said why
            self.diagnostics.close()
            return
        self.diagnostics.publish()   # its own last report goes into the bag too
        start = time.monotonic()
        deadline = start + self.settings.drain_timeout
        self.last_receive, self.last_drain_topic = start, ''
        while (time.monotonic() - self.last_receive < self.settings.drain_idle
               and time.monotonic() < deadline):
            executor.spin_once(timeout_sec=0.05)
        still_coming = time.monotonic() - self.last_receive < self.settings.drain_idle
        if self.last_drain_topic and still_coming:
            self.get_logger().warning(
                f'drain_timeout ({self.settings.drain_timeout:g} s) reached while '
                f'{self.last_drain_topic} still brought messages; closing the bag. A topic '
                'that never goes quiet belongs in periodic_topics')
        writer, self.writer = self.writer, None
        writer.close()
        self.diagnostics.close()
        total = sum(self.counts.values())
        self.get_logger().info(f'closed {self.path}: {total} messages on '
                               f'{len(self.counts)} topics, after draining for '
                               f'{time.monotonic() - start:.1f} s')


def message_class(msgtype: str) -> type:
    """The generated rclpy message class of 'pkg/msg/Name'."""
    package, kind, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{package}.{kind}'), name)


def _rihs01(info) -> str | None:
    """The publisher's RIHS01 type hash as rosbag2 writes it, if the middleware reports one."""
    type_hash = getattr(info, 'topic_type_hash', None)
    value = bytes(getattr(type_hash, 'value', b'') or b'')
    if getattr(type_hash, 'version', 0) != 1 or not any(value):
        return None
    return 'RIHS01_' + value.hex()


def main(args: list[str] | None = None) -> int:
    return run_node(RecorderNode, args, executor='events', name='recorder_node')


if __name__ == '__main__':
    raise SystemExit(main())
