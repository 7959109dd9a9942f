"""QoS profiles of the lg_ros topics, and their translation into rosbags' QoS records.

Gear time series and DropResults are reliable with a history deep enough for several
whole drops (5001 samples at 1 kHz each). The simulator also waits for acknowledgement
before its unacknowledged backlog could outgrow that history, so no sample is lost on the
way to a recorder. Results that late joiners need (the Pareto set, the run config) are
latched: reliable and transient-local. SCM progress is transient-local too, with a deep
history: a low-rate log that a late joiner wants whole.
"""
from __future__ import annotations

from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

SERIES_DEPTH = 20_000   # [messages] four 5 s drops at 1 kHz


def _reliable(depth: int, durability: DurabilityPolicy) -> QoSProfile:
    """Reliable, KEEP_LAST `depth` (at least 1): every lg_ros topic but the recording."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=max(1, int(depth)),
                      reliability=ReliabilityPolicy.RELIABLE, durability=durability)


def series_qos(depth: int = SERIES_DEPTH) -> QoSProfile:
    """Gear time series and DropResults: reliable, volatile, deep history."""
    return _reliable(depth, DurabilityPolicy.VOLATILE)


def latched_qos() -> QoSProfile:
    """The last value for late joiners (Pareto set, run config): transient-local."""
    return _reliable(1, DurabilityPolicy.TRANSIENT_LOCAL)


def progress_qos(depth: int = 1000) -> QoSProfile:
    """SCM progress: reliable and transient-local with a deep history, so a monitor or a
    recorder that joins late (or a restarted optimiser's first messages, sent before
    discovery completes) still sees the run's progress from its start."""
    return _reliable(depth, DurabilityPolicy.TRANSIENT_LOCAL)


def diagnostics_qos(depth: int = 100) -> QoSProfile:
    """/diagnostics: like SCM progress, transient-local, so a late subscriber that asks for
    it (ros2 bag record) gets the recent reports. lg_ros's recorder takes /diagnostics
    volatile instead, to match the volatile reports of other ROS nodes too."""
    return _reliable(depth, DurabilityPolicy.TRANSIENT_LOCAL)


def clock_qos() -> QoSProfile:
    """/clock as rclpy's time source subscribes to it (reliable is compatible with both),
    deep enough that a recorder a few ms behind still gets every tick of a burst."""
    return _reliable(1000, DurabilityPolicy.VOLATILE)


def recording_qos(offered: list[QoSProfile], volatile: bool = False) -> QoSProfile:
    """A subscription that matches every offered profile and keeps every sample.

    Reliability and durability are the strongest that all publishers offer (a stronger
    request would not match). History is KEEP_ALL whatever the publishers keep: a full
    reader cache then withholds acknowledgements instead of dropping samples. `volatile`:
    volatile whatever they offer, for a topic that later publishers may offer volatile
    (a transient-local subscription would never match them) and whose past samples are
    not worth that.
    """
    reliable = bool(offered) and all(
        q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
    latched = bool(offered) and not volatile and all(
        q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def refused_offer(asked: QoSProfile, offered: QoSProfile) -> str:
    """Why DDS never matches a publisher offering `offered` to a subscription asking
    `asked` ('' when it does): the request is stronger in reliability or durability."""
    if (asked.reliability == ReliabilityPolicy.RELIABLE
            and offered.reliability == ReliabilityPolicy.BEST_EFFORT):
        return 'it offers best effort and the subscription asks reliable'
    if (asked.durability == DurabilityPolicy.TRANSIENT_LOCAL
            and offered.durability == DurabilityPolicy.VOLATILE):
        return 'it offers volatile and the subscription asks transient-local'
    return ''


def service_qos(depth: int = 1000) -> QoSProfile:
    """Evaluate/run_drop requests and responses: reliable, and deep enough to queue every
    request an optimiser has outstanding at one simulator. The ROS default (KEEP_LAST 10)
    silently drops the oldest requests when more than 10 wait, so they are never answered."""
    return _reliable(depth, DurabilityPolicy.VOLATILE)


def to_rosbags_qos(profile: QoSProfile):
    """rosbags' `Qos` record of an rclpy profile (the enums share their integer values)."""
    from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                    QosReliability, QosTime)

    def qos_time(duration: Duration) -> QosTime:
        sec, nsec = divmod(int(duration.nanoseconds), 1_000_000_000)
        return QosTime(sec, nsec)

    return Qos(
        history=QosHistory(int(profile.history)),
        depth=int(profile.depth),
        reliability=QosReliability(int(profile.reliability)),
        durability=QosDurability(int(profile.durability)),
        deadline=qos_time(profile.deadline),
        lifespan=qos_time(profile.lifespan),
        liveliness=QosLiveliness(int(profile.liveliness)),
        liveliness_lease_duration=qos_time(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )


__all__ = ['SERIES_DEPTH', 'clock_qos', 'diagnostics_qos', 'latched_qos', 'progress_qos',
           'recording_qos', 'refused_offer', 'series_qos', 'service_qos', 'to_rosbags_qos']
