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
A crash-safe rosbag2 writer over `rosbags`.

rosbags alone loses the whole bag when the process is killed: metadata.yaml is written at
close only, sqlite3 commits at close only and an MCAP file without its footer is refused. So
the bag is split in time: messages go to a split that is an ordinary rosbags writer in
`<bag>/.open/`; about once a second the split is closed (a complete, readable storage file),
moved next to metadata.yaml as `<bag>_<i>.<ext>` and listed in an append-only journal
(`<bag>/.journal.jsonl`, one JSON object per line). A kill loses the open split only, about
the last second. `close()` writes metadata.yaml over every split and removes the journal, so
a properly closed bag is a plain rosbag2 directory; `crawler_ros.bag.recovery` does the same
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
from crawler_ros.bag import recovery, rewrite
from crawler_ros.bag.errors import BagError
from crawler_ros.bag.metadata import JOURNAL, JOURNAL_FORMAT, OPEN_DIR
from rosbags.interfaces import Qos
from rosbags.rosbag2 import Writer, WriterError
from rosbags.typesys import get_types_from_msg, get_typestore, Stores, TypesysError

_PRIMITIVES = {'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
               'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring', 'time', 'duration'}


class _Split:
    """The open split: a rosbags writer in `.open/<name>/` and what went into it."""

    def __init__(self, index: int, name: str, writer: Writer, file: Path, opened: float):
        self.index, self.name, self.writer, self.file = index, name, writer, file
        self.opened = opened
        self.connections = {}
        self.qos = {}
        self.count = 0
        self.counts = {}
        self.start = None
        self.end = None


class BagWriter:
    """
    Records serialized (CDR) messages into a rosbag2 bag that survives being killed.

    `path` is the bag directory to create (it must not exist), `storage` 'mcap' or
    'sqlite3'. `split_seconds` is how old the open split may get before it is closed: a
    kill loses about this much. `typestore` gives the message definitions (default: ROS 2
    Jazzy; types it lacks are loaded from the .msg files under AMENT_PREFIX_PATH).
    `clock` is the monotonic clock of the split age, in seconds (tests inject one).
    Use `open()`, `add_topic()`, `write()`, `tick()` (often), `close()`.
    """

    def __init__(self, path, storage: str = 'mcap', *, split_seconds: float = 1.0,
                 typestore=None, clock: Callable[[], float] = time.monotonic):
        if storage not in meta.STORAGES:
            raise BagError(f'unknown storage {storage!r}: use one of '
                           f'{", ".join(meta.STORAGES)}')
        if not split_seconds > 0.0:
            raise BagError(f'split_seconds must be > 0, got {split_seconds!r}')
        self.path = Path(path)
        self.storage = storage
        self.split_seconds = float(split_seconds)
        self.typestore = typestore if typestore is not None else get_typestore(
            Stores.ROS2_JAZZY)
        self.clock = clock
        self.suffix, self.plugin = meta.STORAGES[storage]
        self.stem = self.path.name
        self.topics = {}
        self.splits = []
        # offered QoS per topic written into each closed split, by file name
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
        """Close the open split, write metadata.yaml and return the bag path; idempotent."""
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
                    split.writer.close()
                except Exception:  # noqa: B902 - then it is torn, repair salvages it
                    self._abort(split)
            self._close_journal()
            recovery.repair(self.path)
            return self.path
        if split is not None and split.count == 0 and self.splits:
            self._discard(split)
        elif split is not None:
            self._finish(split)
        elif not self.splits:
            # A bag needs a storage file, even if nothing was recorded.
            self._finish(self._open_split())
        self._conform_splits()
        meta.write(self.path, meta.build(self.storage, list(self.topics.values()),
                                         self.splits,
                                         {**self.custom_data, 'writer': 'crawler_ros.bag'}))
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

        Splits that hold messages of the topic under the old QoS are rewritten with the new
        one at close (rosbags matches a file's connections to metadata.yaml's by QoS too,
        and would skip their messages).
        """
        self._check_open()
        record = dataclasses.replace(self.topics[name], qos=tuple(offered_qos))
        self._journal({'kind': 'topic', **record.to_json()})
        self.topics[name] = record

    def write(self, topic: str, timestamp_ns: int, data: bytes) -> None:
        """Write one serialized message, stamped `timestamp_ns` (receive time)."""
        self._check_open()
        if topic not in self.topics:
            raise BagError(f'topic {topic} was not added to the bag')
        self._busy = True
        split = self._split if self._split is not None else self._open_split()
        split.writer.write(split.connections[topic], timestamp_ns, data)
        split.count += 1
        split.counts[topic] = split.counts.get(topic, 0) + 1
        split.start = timestamp_ns if split.start is None else min(split.start, timestamp_ns)
        split.end = timestamp_ns if split.end is None else max(split.end, timestamp_ns)
        self.messages += 1
        self.bytes += len(data)
        self.counts[topic] = self.counts.get(topic, 0) + 1
        self._busy = False
        self.tick()

    def tick(self) -> bool:
        """Close the open split if it is due, and say so; call it often (a timer)."""
        split = self._split
        if split is None or split.count == 0 or self._closed:
            return False
        if self.clock() - split.opened < self.split_seconds:
            return False
        self._busy = True
        # still the open split until it is finished: interrupted in there (a SIGINT lands
        # anywhere), close() must see it, or the whole split is lost
        self._finish(split)
        self._split = None
        self._busy = False
        return True

    @property
    def open_messages(self) -> int:
        """Count the messages in the open split: what a kill now would lose."""
        return self._split.count if self._split is not None else 0

    # -- internals ----------------------------------------------------------------------

    def _check_open(self):
        if self._journal_fd is None or self._closed:
            raise BagError(f'bag {self.path} is not open for writing')

    def _journal(self, record: dict):
        # One write() per line: a kill leaves whole lines, or a torn last one at worst.
        os.write(self._journal_fd, (json.dumps(record, sort_keys=True) + '\n').encode())

    def _close_journal(self):
        if self._journal_fd is not None:
            os.close(self._journal_fd)
            self._journal_fd = -1

    def _open_split(self) -> _Split:
        name = f'{self.stem}_{self._index}'
        directory = self.path / OPEN_DIR / name
        writer = Writer(directory, version=meta.VERSION, storage_plugin=self.plugin)
        try:
            writer.open()
        except (OSError, WriterError) as error:
            raise BagError(f'cannot open a split of {self.path}: {error}') from None
        split = _Split(self._index, name, writer, directory / f'{name}{self.suffix}',
                       self.clock())
        self._index += 1
        for record in self.topics.values():
            self._connect(split, record)
        self._split = split
        return split

    def _connect(self, split: _Split, record: meta.TopicRecord):
        msgdef, rihs01 = self._definition(record.msgtype)
        split.qos[record.name] = tuple(record.qos)
        split.connections[record.name] = split.writer.add_connection(
            record.name, record.msgtype, msgdef=msgdef, rihs01=rihs01,
            serialization_format=record.serialization_format,
            offered_qos_profiles=list(record.qos))

    def _finish(self, split: _Split):
        """Close a split, move it beside metadata.yaml and journal it."""
        split.writer.close()
        target = self.path / split.file.name
        os.replace(split.file, target)
        record = meta.SplitRecord(target.name, split.start or 0, split.end or 0, split.count,
                                  dict(split.counts))
        self._journal({'kind': 'split', **record.to_json()})
        self.splits.append(record)
        self._split_qos[record.path] = dict(split.qos)
        shutil.rmtree(split.file.parent, ignore_errors=True)

    def _conform_splits(self):
        """Rewrite the closed splits that hold a topic's messages under an older QoS."""
        for split in self.splits:
            written = self._split_qos.get(split.path, {})
            if any(count and written.get(name, self.topics[name].qos) != self.topics[name].qos
                   for name, count in split.counts.items() if name in self.topics):
                rewrite.conform(self.path / split.path, self.topics)

    def _discard(self, split: _Split):
        self._abort(split)
        shutil.rmtree(split.file.parent, ignore_errors=True)

    @staticmethod
    def _abort(split: Optional[_Split]):
        if split is not None:
            try:
                split.writer.abort()
            except Exception:  # noqa: B902 - best effort, the split is dropped or repaired
                pass

    def _definition(self, msgtype: str) -> tuple:
        """Return the message definition and RIHS01 hash of a type, cached."""
        if msgtype not in self._definitions:
            if msgtype not in self.typestore.fielddefs:
                load_definition(self.typestore, msgtype)
            msgdef, _ = self.typestore.generate_msgdef(msgtype, ros_version=2)
            self._definitions[msgtype] = (msgdef, self.typestore.hash_rihs01(msgtype))
        return self._definitions[msgtype]


def load_definition(typestore, msgtype: str, _depth: int = 0) -> None:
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
