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
A crash-safe rosbag2 writer: one storage file per run, or per size or duration if asked.

rosbags alone loses the whole bag when the process is killed: metadata.yaml is written at
close only, sqlite3 commits at close only and an MCAP file without its footer is refused.
So the file being written lives in `<bag>/.open/<name>/`, and every topic and every closed
file goes into an append-only journal (`<bag>/.journal.jsonl`, one JSON object per line):

- MCAP: the file is written in chunks, each self-contained; the chunk in progress is
  ended and handed to the OS once its oldest message was received `flush_seconds` ago
  (the time a message waited before its write counts: a recorder behind its readers
  flushes sooner), at most every MIN_FLUSH_INTERVAL, so a kill loses what came after the
  last flush (about `flush_seconds`), and `crawler bag repair` keeps every complete chunk
  (`crawler_ros.bag.recovery`). The recorder flushes MCAP after 0.5 s.
- sqlite3: rosbags commits only at close, so the file itself is closed (and the next one
  opened at the next message) about once a second: a kill loses the open file.

A file is also closed, and the next one started, once it reaches `max_bag_size` bytes or
spans more than `max_bag_duration` seconds of stamps (rosbag2's `--max-bag-size` and
`--max-bag-duration`; 0 = no limit). A closed file is moved beside metadata.yaml as
`<bag>_<i>.<ext>`. `close()` writes metadata.yaml over every file and removes the
journal, so a properly closed bag is a plain rosbag2 directory; the repair does the same
for a killed one, from the journal and the files on disk.
"""

import dataclasses
import json
import os
from pathlib import Path
import re
import shutil
import time
from typing import Callable, Optional, Sequence

from crawler_ros.bag import metadata as meta
from crawler_ros.bag import recovery, rewrite, storage as files
from crawler_ros.bag.errors import BagError
from crawler_ros.bag.metadata import JOURNAL, JOURNAL_FORMAT, OPEN_DIR
from rosbags.interfaces import Qos
from rosbags.typesys import get_types_from_msg, get_typestore, Stores, TypesysError
from rosbags.typesys.store import Typestore

# [s] between two MCAP flushes at least: a recorder more than flush_seconds behind would
# otherwise end a chunk per message. A sqlite3 flush closes a file: flush_seconds apart
# at least, or a recorder behind (fast mode) closes ten files a second, falls further
# behind and closes more (it was killed at its stop, 15 s on)
MIN_FLUSH_INTERVAL = 0.1

_PRIMITIVES = {'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
               'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring', 'time', 'duration'}


class _Split:
    """The open file: a storage file in `.open/<name>/` and what a kill would lose of it."""

    def __init__(self, file: files.StorageFile):
        self.file = file
        self.qos = {}
        self.unflushed = 0      # messages written since the last flush
        self.pending_since = 0.0  # clock time at which the first of them was received


class BagWriter:
    """
    Records serialized (CDR) messages into a rosbag2 bag that survives being killed.

    Use `open()`, `add_topic()`, `write()`, `tick()` (often), `close()`.

    Args:
        path: the bag directory to create (it must not exist).
        storage: 'mcap' or 'sqlite3'.
        max_bag_size: the next message starts a new file once the open one is at this many
            bytes on disk (rosbag2's --max-bag-size); 0 = no limit.
        max_bag_duration: the next message starts a new file when it would make the open
            one span more than this many seconds of stamps (rosbag2's --max-bag-duration);
            0 = no limit.
        flush_seconds: how long a message may wait before a kill leaves it readable (MCAP:
            the chunk is flushed; sqlite3: the file is closed).
        typestore: the message definitions (default: ROS 2 Jazzy; types it lacks are loaded
            from the .msg files under AMENT_PREFIX_PATH).
        clock: the monotonic clock of `flush_seconds` [s] (tests inject one).
    """

    def __init__(self, path, storage: str = 'mcap', *, max_bag_size: int = 0,
                 max_bag_duration: float = 0, flush_seconds: float = 1.0, typestore=None,
                 clock: Callable[[], float] = time.monotonic):
        if storage not in meta.STORAGES:
            raise BagError(f'unknown storage {storage!r}: use one of '
                           f'{", ".join(meta.STORAGES)}')
        if not flush_seconds > 0.0:
            raise BagError(f'flush_seconds must be > 0, got {flush_seconds!r}')
        for name, value in (('max_bag_size', max_bag_size),
                            ('max_bag_duration', max_bag_duration)):
            if not value >= 0:
                raise BagError(f'{name} must be >= 0 (0 = no limit), got {value!r}')
        self.path = Path(path)
        self.storage = storage
        self.max_bag_size = int(max_bag_size)
        self.max_bag_duration_ns = int(round(max_bag_duration * 1e9))
        self.flush_seconds = float(flush_seconds)
        self._flushed_at = -1e9  # clock time of the last flush
        self.typestore = typestore if typestore is not None else get_typestore(
            Stores.ROS2_JAZZY)
        self.clock = clock
        self.suffix = meta.STORAGES[storage][0]
        self.stem = self.path.name
        self.topics = {}
        self.splits = []
        # offered QoS per topic written into each closed file, by file name
        self._split_qos = {}
        self.messages = 0
        self.bytes = 0
        self.counts = {}
        self._definitions = {}
        self._split = None
        self._index = 0
        self._journal_fd = None
        self._busy = False
        self._closed = False
        # metadata.yaml's custom_data (string values), besides the writer's name
        self.custom_data = {}

    # -- life cycle ---------------------------------------------------------------------

    def open(self) -> 'BagWriter':  # noqa: A003 - rosbags' name for it
        """Create the bag directory and its journal; return self."""
        if self.path.exists():
            raise BagError(f'{self.path} exists already: choose another bag directory')
        try:
            self.path.mkdir(parents=True)
            self._journal_fd = os.open(self.path / JOURNAL,
                                       os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_APPEND,
                                       0o644)
        except OSError as error:
            raise BagError(f'cannot create bag {self.path}: {error.strerror}') from None
        self._journal({'kind': 'bag', 'format': JOURNAL_FORMAT, 'storage': self.storage,
                       'version': meta.VERSION, 'stem': self.stem})
        return self

    def close(self) -> Path:
        """Close the open file, write metadata.yaml and return the bag path; idempotent."""
        if self._closed:
            return self.path
        self._closed = True
        if self._journal_fd is None:
            return self.path
        split, self._split = self._split, None
        if self._busy:
            # Interrupted inside write() or a rotation (Ctrl-C lands anywhere): close what
            # can be closed where it is and let repair() judge every file, as after a kill.
            if split is not None:
                try:
                    split.file.close(self._custom())
                except Exception:  # noqa: B902 - then it is torn, repair salvages it
                    self._abort(split)
            self._close_journal()
            recovery.repair(self.path)
            return self.path
        if split is not None and split.file.count == 0 and self.splits:
            files.remove(split.file)
        elif split is not None:
            self._finish(split)
        elif not self.splits:
            # A bag needs a storage file, even if nothing was recorded.
            self._finish(self._open_split())
        self._conform_splits()
        meta.write(self.path, meta.build(self.storage, list(self.topics.values()),
                                         self.splits, self._custom()))
        self._close_journal()
        os.unlink(self.path / JOURNAL)
        shutil.rmtree(self.path / OPEN_DIR, ignore_errors=True)
        return self.path

    def __enter__(self) -> 'BagWriter':
        """Open; unlike rosbags' Writer, leaving on an exception still keeps the data."""
        return self.open()

    def __exit__(self, *exc) -> bool:
        """Close (on an exception too: what was recorded is kept)."""
        self.close()
        return False

    # -- recording ----------------------------------------------------------------------

    def add_topic(self, name: str, msgtype: str, offered_qos: Sequence[Qos] = (),
                  serialization_format: str = 'cdr') -> meta.TopicRecord:
        """
        Declare a topic before writing to it; its offered QoS goes into the metadata.

        A BagError if the type is unknown or the topic exists with another type.
        """
        self._check_open()
        known = self.topics.get(name)
        if known is not None:
            if known.msgtype != msgtype:
                raise BagError(f'topic {name} is recorded as {known.msgtype}, not {msgtype}')
            return known
        _, rihs01 = self._definition(msgtype)
        record = meta.TopicRecord(name, msgtype, rihs01, tuple(offered_qos),
                                  serialization_format)
        self._journal({'kind': 'topic', **record.to_json()})
        self.topics[name] = record
        if self._split is not None:
            self._busy = True
            self._connect(self._split, record)
            self._busy = False
        return record

    def set_offered_qos(self, name: str, offered_qos: Sequence[Qos]) -> None:
        """
        Replace a topic's offered QoS (once its publishers are known) in the metadata.

        Files that hold messages of the topic under the old QoS are rewritten with the new
        one at close (rosbags matches a file's connections to metadata.yaml's by QoS too,
        and would skip their messages).
        """
        self._check_open()
        record = dataclasses.replace(self.topics[name], qos=tuple(offered_qos))
        self._journal({'kind': 'topic', **record.to_json()})
        self.topics[name] = record

    def write(self, topic: str, timestamp_ns: int, data: bytes,
              received: Optional[float] = None) -> None:
        """
        Write one serialized message.

        Args:
            topic: its topic (added).
            timestamp_ns: its stamp in the bag (the receive time).
            data: the CDR bytes.
            received: when it was received, on `clock` (default now): the flush is due
                `flush_seconds` after the earliest unflushed message was received.
        """
        self._check_open()
        if topic not in self.topics:
            raise BagError(f'topic {topic} was not added to the bag')
        self._busy = True
        split = self._split
        if split is not None and self._full(split, timestamp_ns):
            # still the open file until it is finished (see tick())
            self._finish(split)
            self._split = split = None
        if split is None:
            split = self._open_split()
        split.file.write(topic, timestamp_ns, data)
        received = self.clock() if received is None else received
        if not split.unflushed or received < split.pending_since:
            split.pending_since = received
        split.unflushed += 1
        self.messages += 1
        self.bytes += len(data)
        self.counts[topic] = self.counts.get(topic, 0) + 1
        self._busy = False
        self.tick()

    def tick(self) -> bool:
        """Make the open file safe if its oldest unsafe message is due; call it often."""
        split = self._split
        if split is None or not split.unflushed or self._closed:
            return False
        now = self.clock()
        least = MIN_FLUSH_INTERVAL if split.file.durable_flush else self.flush_seconds
        if now - split.pending_since < self.flush_seconds or now - self._flushed_at < least:
            return False
        self._busy = True
        self._flushed_at = now
        if split.file.durable_flush:
            split.file.flush()
            split.unflushed = 0
        else:
            # still the open file until it is finished: interrupted in there (a SIGINT
            # lands anywhere), close() must see it, or the whole file is lost
            self._finish(split)
            self._split = None
        self._busy = False
        return True

    @property
    def open_messages(self) -> int:
        """Count the messages a kill now would lose (not flushed, or in the open file)."""
        return self._split.unflushed if self._split is not None else 0

    # -- internals ----------------------------------------------------------------------

    def _check_open(self):
        if self._journal_fd is None or self._closed:
            raise BagError(f'bag {self.path} is not open for writing')

    def _custom(self) -> dict:
        return {**self.custom_data, 'writer': 'crawler_ros.bag'}

    def _journal(self, record: dict):
        # One write() per line: a kill leaves whole lines, or a torn last one at worst.
        os.write(self._journal_fd, (json.dumps(record, sort_keys=True) + '\n').encode())

    def _close_journal(self):
        if self._journal_fd is not None:
            os.close(self._journal_fd)
            self._journal_fd = -1

    def _full(self, split: _Split, timestamp_ns: int) -> bool:
        """Tell whether the next message starts a new file (rosbag2's rules)."""
        file = split.file
        if not file.count:
            return False
        if self.max_bag_size and file.size >= self.max_bag_size:
            return True
        return bool(self.max_bag_duration_ns) and \
            timestamp_ns - file.start > self.max_bag_duration_ns

    def _open_split(self) -> _Split:
        file = files.create(self.path / OPEN_DIR / f'{self.stem}_{self._index}', self.storage)
        split = _Split(file)
        self._index += 1
        for record in self.topics.values():
            self._connect(split, record)
        self._split = split
        return split

    def _connect(self, split: _Split, record: meta.TopicRecord):
        msgdef, _ = self._definition(record.msgtype)
        split.qos[record.name] = tuple(record.qos)
        split.file.add_connection(record, msgdef)

    def _finish(self, split: _Split):
        """Close a file, move it beside metadata.yaml and journal it."""
        split.file.close(self._custom())
        target = self.path / split.file.path.name
        os.replace(split.file.path, target)
        record = split.file.record()
        self._journal({'kind': 'split', **record.to_json()})
        self.splits.append(record)
        self._split_qos[record.path] = dict(split.qos)
        shutil.rmtree(split.file.path.parent, ignore_errors=True)

    def _conform_splits(self):
        """Rewrite the closed files that hold a topic's messages under an older QoS."""
        for split in self.splits:
            written = self._split_qos.get(split.path, {})
            if any(count and written.get(name, self.topics[name].qos) != self.topics[name].qos
                   for name, count in split.counts.items() if name in self.topics):
                rewrite.conform(self.path / split.path, self.topics, self._custom())

    @staticmethod
    def _abort(split: Optional[_Split]):
        if split is not None:
            try:
                split.file.abort()
            except Exception:  # noqa: B902 - best effort, the file is dropped or repaired
                pass

    def _definition(self, msgtype: str) -> tuple:
        """Return the message definition and RIHS01 hash of a type, cached."""
        if msgtype not in self._definitions:
            if msgtype not in self.typestore.fielddefs:
                load_definition(self.typestore, msgtype)
            msgdef, _ = self.typestore.generate_msgdef(msgtype, ros_version=2)
            self._definitions[msgtype] = (msgdef, self.typestore.hash_rihs01(msgtype))
        return self._definitions[msgtype]


def load_definition(typestore: Typestore, msgtype: str, _depth: int = 0) -> None:
    """
    Register a type missing from `typestore` from its .msg file under AMENT_PREFIX_PATH.

    A BagError if no definition is found or it does not parse.
    """
    if _depth > 32:
        raise BagError(f'message type {msgtype}: definitions nest too deep')
    parts = msgtype.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    if len(parts) != 3:
        raise BagError(f'invalid message type name {msgtype!r}')
    package, kind, name = parts
    text = None
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        candidate = Path(prefix, 'share', package, kind, f'{name}.msg') if prefix else None
        if candidate is not None and candidate.is_file():
            text = candidate.read_text(encoding='utf-8')
            break
    if text is None:
        raise BagError(f'unknown message type {msgtype}: not in the Jazzy typestore and no '
                       f'{package}/{kind}/{name}.msg under AMENT_PREFIX_PATH')
    for dependency in _dependencies(text, package):
        if dependency not in typestore.fielddefs:
            load_definition(typestore, dependency, _depth + 1)
    try:
        typestore.register(get_types_from_msg(text, f'{package}/{kind}/{name}'))
    except TypesysError as error:
        raise BagError(f'message type {msgtype}: {error}') from None


def _dependencies(text: str, package: str) -> list:
    """Return the full names of the non-primitive field types of a .msg text."""
    found = []
    for line in text.splitlines():
        line = line.split('#', 1)[0].strip()
        if not line or line.startswith('---'):
            continue
        token = re.split(r'[\s\[<]', line, maxsplit=1)[0]
        if token in _PRIMITIVES:
            continue  # constants are primitives too
        if token == 'Header':
            found.append('std_msgs/msg/Header')
        elif '/' in token:
            pkg, typ = token.split('/', 1)
            found.append(f'{pkg}/msg/{typ}' if '/' not in typ else token)
        else:
            found.append(f'{package}/msg/{token}')
    return found
