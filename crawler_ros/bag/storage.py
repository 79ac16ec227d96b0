# Copyright 2026 crawler_ros maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
The storage files of a bag, behind one small interface (`StorageFile`).

- MCAP (`McapFile`): the `mcap` library's writer, chunked (zstd per chunk, CRCs on).
  `flush()` ends the chunk in progress and hands it to the OS, so a process killed after
  it leaves a file whose every complete chunk the library's StreamReader reads back
  (`crawler_ros.bag.recovery`). `close()` writes the summary (schemas, channels, chunk and
  message indexes, statistics) and the `rosbag2` metadata record, as rosbag2's own MCAP
  plugin does; each channel carries `offered_qos_profiles` and `topic_type_hash`.
- sqlite3 (`Sqlite3File`): rosbags' writer, which commits only at close, so `flush()` can
  make nothing safe (`durable_flush` is False): the bag writer closes the file instead.

Each file is written as `<directory>/<directory name><suffix>`, in a directory it creates.
"""

from pathlib import Path
import shutil
from typing import Optional, Protocol

from crawler_ros.bag import metadata as meta
from crawler_ros.bag.errors import BagError
from mcap.writer import CompressionType, Writer as McapWriter
from rosbags.rosbag2 import Writer, WriterError
import yaml

# A chunk is written once this big [bytes] (rosbag2's MCAP default is 768 KiB), or at flush.
CHUNK_SIZE = 1024 * 1024
LIBRARY = 'crawler_ros.bag (mcap python library)'
_IDL_PREFIX = '=' * 80 + '\nIDL: '


class StorageFile(Protocol):
    """One storage file being written."""

    path: Path
    durable_flush: bool  # whether flush() leaves every message so far readable after a kill

    @property
    def size(self) -> int:
        """Return the bytes written so far (the chunk in memory not counted)."""

    def add_connection(self, topic: meta.TopicRecord, msgdef: str) -> None:
        """Declare a topic (once per file) with its message definition."""

    def write(self, topic: str, timestamp_ns: int, data: bytes) -> None:
        """Write one serialized message of a declared topic."""

    def flush(self) -> None:
        """Hand what was written to the OS in a form a kill leaves readable, if it can."""

    def record(self) -> meta.SplitRecord:
        """Return what the file holds: name, time span, counts."""

    def close(self, custom_data: dict) -> None:
        """Finish the file (index, summary, metadata); idempotent."""

    def abort(self) -> None:
        """Stop writing and leave the file as it is; idempotent."""


def create(directory: Path, storage: str) -> StorageFile:
    """
    Create a storage file in a directory of its own; a BagError if it cannot be created.

    Args:
        directory: where the file goes, as `<directory>/<directory.name><suffix>`; it must
            not exist.
        storage: 'mcap' or 'sqlite3'.

    Returns:
        The file, open for writing.
    """
    try:
        if storage == 'mcap':
            return McapFile(directory)
        return Sqlite3File(directory)
    except (OSError, WriterError) as error:
        raise BagError(f'cannot create a bag file in {directory}: {error}') from None


class _Counted:
    """What went into a file: counts per topic and the span of the stamps."""

    def __init__(self, path: Path):
        self.path = path
        self.topics = {}
        self.count = 0
        self.counts = {}
        self.start: Optional[int] = None
        self.end: Optional[int] = None

    def _count(self, topic: str, timestamp_ns: int) -> None:
        self.count += 1
        self.counts[topic] = self.counts.get(topic, 0) + 1
        self.start = timestamp_ns if self.start is None else min(self.start, timestamp_ns)
        self.end = timestamp_ns if self.end is None else max(self.end, timestamp_ns)

    def record(self) -> meta.SplitRecord:
        """Return what the file holds: name, time span, counts."""
        return meta.SplitRecord(self.path.name, self.start or 0, self.end or 0, self.count,
                                dict(self.counts))


class McapFile(_Counted):
    """An MCAP file written by the `mcap` library, readable after a kill up to its flush."""

    durable_flush = True

    def __init__(self, directory: Path):
        directory.mkdir(parents=True)
        super().__init__(directory / f'{directory.name}.mcap')
        self._stream = open(self.path, 'xb')
        self._writer = McapWriter(self._stream, chunk_size=CHUNK_SIZE,
                                  compression=CompressionType.ZSTD)
        self._writer.start(profile='ros2', library=LIBRARY)
        self._schemas = {}
        self._channels = {}

    @property
    def size(self) -> int:
        """Return the bytes written so far (the chunk in memory not counted)."""
        return self._stream.tell()

    def add_connection(self, topic: meta.TopicRecord, msgdef: str) -> None:
        """Declare a topic (its first declaration in the file holds) with its definition."""
        if topic.name in self._channels:
            return
        schema = self._schemas.get(topic.msgtype)
        if schema is None:
            encoding = 'ros2idl' if msgdef.startswith(_IDL_PREFIX) else 'ros2msg'
            schema = self._writer.register_schema(topic.msgtype, encoding, msgdef.encode())
            self._schemas[topic.msgtype] = schema
        self._channels[topic.name] = self._writer.register_channel(
            topic.name, topic.serialization_format, schema,
            {'offered_qos_profiles': meta.qos_to_yaml(topic.qos),
             'topic_type_hash': topic.rihs01})
        self.topics[topic.name] = topic

    def write(self, topic: str, timestamp_ns: int, data: bytes) -> None:
        """Write one serialized message (log and publish time: `timestamp_ns`)."""
        self._writer.add_message(self._channels[topic], timestamp_ns, data, timestamp_ns)
        self._count(topic, timestamp_ns)

    def flush(self) -> None:
        """End the chunk in progress and hand the file's bytes to the OS (no fsync)."""
        self._writer.flush()

    def close(self, custom_data: dict) -> None:
        """Write the rosbag2 metadata record, the summary and the footer; idempotent."""
        if self._stream.closed:
            return
        document = meta.file_document('mcap', list(self.topics.values()), self.record(),
                                      custom_data)
        self._writer.add_metadata('rosbag2', {'serialized_metadata': yaml.safe_dump(
            document, sort_keys=False, default_flow_style=False)})
        self._writer.finish()
        self._stream.close()

    def abort(self) -> None:
        """Close the stream as it is: a torn file, for the recovery; idempotent."""
        if not self._stream.closed:
            try:
                self._stream.close()
            except OSError:
                pass


class Sqlite3File(_Counted):
    """A sqlite3 file written by rosbags, which commits only at close."""

    durable_flush = False

    def __init__(self, directory: Path):
        super().__init__(directory / f'{directory.name}.db3')
        self._writer = Writer(directory, version=meta.VERSION,
                              storage_plugin=meta.STORAGES['sqlite3'][1])
        self._writer.open()
        self._connections = {}
        self._bytes = 0
        self._done = False

    @property
    def size(self) -> int:
        """Return the bytes of the messages written so far (nothing is on disk until close)."""
        return self._bytes

    def add_connection(self, topic: meta.TopicRecord, msgdef: str) -> None:
        """Declare a topic (its first declaration in the file holds) with its definition."""
        if topic.name in self._connections:
            return
        self._connections[topic.name] = self._writer.add_connection(
            topic.name, topic.msgtype, msgdef=msgdef, rihs01=topic.rihs01,
            serialization_format=topic.serialization_format,
            offered_qos_profiles=list(topic.qos))
        self.topics[topic.name] = topic

    def write(self, topic: str, timestamp_ns: int, data: bytes) -> None:
        """Write one serialized message."""
        self._writer.write(self._connections[topic], timestamp_ns, data)
        self._bytes += len(data)
        self._count(topic, timestamp_ns)

    def flush(self) -> None:
        """Do nothing: rosbags commits at close only."""

    def close(self, custom_data: dict) -> None:
        """Commit and close; idempotent. rosbags writes a metadata.yaml beside the file."""
        if not self._done:
            self._done = True
            self._writer.close()

    def abort(self) -> None:
        """Roll back and close; idempotent."""
        if not self._done:
            self._done = True
            self._writer.abort()


def remove(file: StorageFile) -> None:
    """Abort a storage file and remove the directory it was created in."""
    file.abort()
    shutil.rmtree(file.path.parent, ignore_errors=True)
