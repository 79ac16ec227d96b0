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
Reading bags offline (rosbags, no rclpy): summaries, raw and deserialized messages.

Every failure comes out as a `BagError` whose message is one line naming the bag and what
is wrong with it (missing, not repaired after a kill, truncated, unknown topic).
"""

from dataclasses import dataclass
from pathlib import Path
import sqlite3
from typing import Iterable, Iterator, Optional, Tuple, Union

from crawler_ros.bag import metadata as meta
from crawler_ros.bag.errors import BagError
from crawler_ros.bag.metadata import JOURNAL, OPEN_DIR
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.rosbag2 import Reader, ReaderError
from rosbags.serde import SerdeError
from rosbags.typesys import get_typestore, Stores, TypesysError
import yaml

# What rosbags, sqlite and the file system raise on a damaged or truncated bag.
_READ_ERRORS = (AnyReaderError, ReaderError, SerdeError, TypesysError, OSError,
                sqlite3.Error, yaml.YAMLError, KeyError, ValueError, TypeError, AssertionError,
                IndexError, EOFError)


@dataclass(frozen=True)
class TopicSummary:
    """One topic of a bag."""

    name: str
    msgtype: str
    count: int
    qos: tuple


@dataclass(frozen=True)
class BagSummary:
    """What metadata.yaml says about a bag."""

    path: Path
    storage: str
    files: tuple
    start_ns: int
    end_ns: int
    message_count: int
    topics: tuple
    custom_data: dict

    @property
    def duration_ns(self) -> int:
        """Return the time from the first to the last message [ns]."""
        return self.end_ns - self.start_ns if self.message_count else 0

    def topic(self, name: str) -> Optional[TopicSummary]:
        """Return the topic called `name`, or None."""
        return next((t for t in self.topics if t.name == name), None)


def check_bag(path: Union[str, Path]) -> Path:
    """Return the bag directory as a Path, or raise a BagError saying why it is not one."""
    bag = Path(path)
    if not bag.exists():
        raise BagError(f'no such bag: {bag}')
    if not bag.is_dir():
        raise BagError(f'{bag} is not a bag directory (rosbag2 bags are directories)')
    if not (bag / meta.METADATA).is_file():
        killed = (bag / JOURNAL).exists() or (bag / OPEN_DIR).exists() or any(
            meta.storage_of(p) for p in bag.iterdir())
        if killed:
            raise BagError(f'{bag} has no metadata.yaml (was the recorder killed?): '
                           f'run `crawler bag repair {bag}`')
        raise BagError(f'{bag} is not a rosbag2 bag: no metadata.yaml')
    return bag


def _unreadable(bag: Path, error: BaseException) -> BagError:
    text = ' '.join(str(error).split()) or type(error).__name__
    return BagError(f'cannot read bag {bag}: {text} (a truncated or damaged file? '
                    f'`crawler bag repair {bag}` keeps what is readable)')


def summary(path: Union[str, Path]) -> BagSummary:
    """Summarize a bag from its metadata, after checking that its files open."""
    bag = check_bag(path)
    try:
        document = yaml.safe_load((bag / meta.METADATA).read_text(encoding='utf-8'))
        info = document['rosbag2_bagfile_information']
        with Reader(bag) as reader:
            topics = tuple(
                TopicSummary(c.topic, c.msgtype, c.msgcount,
                             tuple(c.ext.offered_qos_profiles))
                for c in reader.connections)
            count = reader.message_count
            start = reader.start_time if count else 0
            end = reader.end_time - 1 if count else 0
        return BagSummary(bag, info['storage_identifier'],
                          tuple(info.get('relative_file_paths', [])), start, end, count,
                          topics, dict(info.get('custom_data') or {}))
    except _READ_ERRORS as error:
        raise _unreadable(bag, error) from None


def _select(reader: AnyReader, bag: Path, topics: Optional[Iterable[str]]) -> list:
    if topics is None:
        return list(reader.connections)
    wanted = list(topics)
    present = {c.topic for c in reader.connections}
    missing = [t for t in wanted if t not in present]
    if missing:
        raise BagError(f'not in bag {bag}: {", ".join(missing)} (it has '
                       f'{", ".join(sorted(present)) or "no topics"})')
    return [c for c in reader.connections if c.topic in wanted]


def _iterate(path, topics, convert):
    """Yield `(topic, msgtype, timestamp_ns, convert(reader, data, msgtype))` in time order."""
    bag = check_bag(path)
    try:
        with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
            connections = _select(reader, bag, topics)
            if not connections:
                return
            for connection, timestamp, data in reader.messages(connections=connections):
                yield (connection.topic, connection.msgtype, timestamp,
                       convert(reader, data, connection.msgtype))
    except _READ_ERRORS as error:
        raise _unreadable(bag, error) from None


def read_raw(path: Union[str, Path], topics: Optional[Iterable[str]] = None
             ) -> Iterator[Tuple[str, str, int, bytes]]:
    """
    Yield `(topic, msgtype, timestamp_ns, serialized CDR bytes)` in time order.

    `topics` selects topics (default: all); one that the bag lacks is a BagError.
    """
    yield from _iterate(path, topics, lambda reader, data, msgtype: bytes(data))


def read_messages(path: Union[str, Path], topics: Optional[Iterable[str]] = None
                  ) -> Iterator[Tuple[str, str, int, object]]:
    """
    Yield `(topic, msgtype, timestamp_ns, message)` in time order, deserialized.

    Messages are rosbags' message classes: the fields are named as in ROS
    (`msg.header.stamp.sec`, `msg.pose.pose.position.x`), numeric arrays are numpy arrays.
    `topics` selects topics (default: all); one that the bag lacks is a BagError.
    """
    yield from _iterate(path, topics, lambda reader, data, msgtype: reader.deserialize(
        data, msgtype))


def expect_type(bag_summary: BagSummary, topic: str, msgtype: str) -> bool:
    """Tell whether the bag has `topic`; a BagError if it has it with another type."""
    found = bag_summary.topic(topic)
    if found is None:
        return False
    if found.msgtype != msgtype:
        raise BagError(f'{topic} in bag {bag_summary.path} has type {found.msgtype}, '
                       f'expected {msgtype}')
    return True
