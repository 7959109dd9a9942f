"""A reliable publisher that never outruns its history: no sample lost to a slow reader.

A KEEP_LAST writer drops its oldest sample when the history is full, acknowledged or
not; a KEEP_ALL writer instead fails `publish` once its resources are exhausted. Both lose
data under a burst of 15 000 messages per drop. So the history is sized for several
drops and, before a burst could overflow what is still unacknowledged, the publisher
waits for every matched reader to acknowledge. A reliable KEEP_ALL reader (the recorder)
then holds every sample until it is taken.
"""
from __future__ import annotations

from rclpy.duration import Duration


class AckedPublisher:

    def __init__(self, node, msg_type, topic: str, qos, ack_timeout: float) -> None:
        self.publisher = node.create_publisher(msg_type, topic, qos)
        self.depth = int(qos.depth)
        self.ack_timeout = float(ack_timeout)
        self.backlog = 0            # samples published since every reader last acknowledged
        self._logger = node.get_logger()

    @property
    def topic(self) -> str:
        return self.publisher.topic_name

    def reserve(self, count: int) -> None:
        """Make room for `count` samples: wait for acks if they might not fit."""
        if self.backlog + count > self.depth:
            self.wait_for_acks()

    def publish(self, msg) -> None:
        if self.backlog >= self.depth:
            self.wait_for_acks()
        self.publisher.publish(msg)
        self.backlog += 1

    def wait_for_acks(self) -> bool:
        if self.backlog == 0:
            return True
        acked = self.publisher.wait_for_all_acked(Duration(seconds=self.ack_timeout))
        if not acked:
            self._logger.warning(f'{self.topic}: readers did not acknowledge {self.backlog} '
                                 f'samples within {self.ack_timeout:g} s')
        self.backlog = 0
        return acked
