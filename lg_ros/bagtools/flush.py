"""Periodic flushing of a rosbags MCAP writer, so a killed recorder loses one interval at most.

rosbags' McapWriter buffers messages in an in-memory chunk and writes it only when it
exceeds 1 MiB or at close(). A recorder that is SIGKILLed therefore loses up to 1 MiB of
messages plus, in the first chunk, the schema and channel records. Closing the pending
chunk on a timer writes a complete, self-describing Chunk record (schemas and channels
first appear inside the first chunk) that `lg bag repair` can read back.
"""
from __future__ import annotations

import os
from typing import TYPE_CHECKING

from rosbags.rosbag2.storage_mcap import McapWriter

if TYPE_CHECKING:
    from rosbags.rosbag2 import Writer


def flush_writer(writer: Writer, *, fsync: bool = False) -> int:
    """Write the writer's pending MCAP chunk to the OS; return how many messages it held.

    Everything written before this call survives a SIGKILL of the process. With
    fsync=True it also survives a power cut, at the cost of a disk sync.
    """
    storage = writer.storage  # rosbags keeps no public flush; its storage plugin does the work
    if not isinstance(storage, McapWriter):
        return 0
    pending = sum(len(offsets) for offsets in storage.chunk.msgs.values())
    if pending:
        storage.close_chunk()
    storage.bio.flush()
    if fsync:
        os.fsync(storage.bio.fileno())
    return pending
