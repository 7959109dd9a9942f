"""Bag tools: keep rosbag2 MCAP bags recoverable and recover them after a crash.

- `flush_writer` bounds what a SIGKILL can cost a rosbags Writer to one flush interval.
- `salvage_records` reads every complete record of a truncated MCAP file.
- `repair_bag` rebuilds a killed bag: an indexed MCAP plus a rosbag2 v9 metadata.yaml.
- `summarise_bag` says what a bag holds, as `ros2 bag info` does.
"""
from lg_ros.bagtools.flush import flush_writer
from lg_ros.bagtools.info import BagInfoError, BagSummary, TopicSummary, summarise_bag
from lg_ros.bagtools.repair import RepairReport, bag_needs_repair, repair_bag
from lg_ros.bagtools.salvage import Salvage, salvage_records

__all__ = [
    'BagInfoError',
    'BagSummary',
    'RepairReport',
    'Salvage',
    'TopicSummary',
    'bag_needs_repair',
    'flush_writer',
    'repair_bag',
    'salvage_records',
    'summarise_bag',
]
