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
Make a killed bag whole again: metadata.yaml rebuilt from every split that reached disk.

The journal (its layout in `crawler_ros.bag.metadata`) gives the topics, their offered QoS and the
order of the splits; the files themselves are the truth for what they hold: each is read
through (rosbags' own reader) and one that does not read is left out. The split that was
open at the kill is salvaged where it can be: an MCAP split keeps the chunks that were
completely written, a sqlite3 split what was committed (rosbags commits at close, so
usually nothing); then the journal and `.open/` are removed.
"""

from dataclasses import dataclass, field
import json
import os
from pathlib import Path
import re
import shutil
import sqlite3
import struct
from typing import Optional

from crawler_ros.bag import metadata as meta
from crawler_ros.bag import rewrite
from crawler_ros.bag.errors import BagError
from crawler_ros.bag.metadata import JOURNAL, OPEN_DIR
from rosbags.rosbag2 import Reader, Writer
from rosbags.typesys import get_types_from_msg, get_typestore, Stores
import yaml

_MAGIC = b'\x89MCAP0\r\n'


@dataclass
class RepairReport:
    """What `repair` found and did."""

    path: Path
    storage: str
    files: list = field(default_factory=list)
    dropped: list = field(default_factory=list)
    salvaged: int = 0
    messages: int = 0
    was_whole: bool = False

    def summary(self) -> str:
        """Return one line for the user."""
        if self.was_whole:
            return f'{self.path}: bag is whole ({self.messages} messages), nothing to repair'
        text = (f'{self.path}: repaired, {self.messages} messages in {len(self.files)} '
                f'{self.storage} file(s)')
        if self.salvaged:
            text += f', {self.salvaged} salvaged from the split open at the kill'
        if self.dropped:
            text += f'; left out (unreadable): {", ".join(self.dropped)}'
        return text


def read_journal(bag: Path) -> dict:
    """Read the journal of a bag: storage, topics and splits; a torn last line is ignored."""
    state = {'storage': None, 'stem': bag.name, 'topics': {}, 'splits': []}
    path = bag / JOURNAL
    if not path.is_file():
        return state
    for line in path.read_text(encoding='utf-8', errors='replace').splitlines():
        try:
            record = json.loads(line)
            kind = record['kind']
            if kind == 'bag':
                state['storage'] = record['storage']
                state['stem'] = record.get('stem', bag.name)
            elif kind == 'topic':
                topic = meta.TopicRecord.from_json(record)
                state['topics'][topic.name] = topic  # the last word: offered QoS once known
            elif kind == 'split':
                state['splits'].append(meta.SplitRecord.from_json(record))
        except (ValueError, KeyError, TypeError, AttributeError):
            continue  # torn by the kill
    return state


def repair(path, *, force: bool = False) -> RepairReport:
    """
    Rebuild metadata.yaml of a bag from its journal and storage files.

    A bag that already has metadata.yaml, no journal and reads cleanly is left alone
    unless `force`. A BagError if `path` is not a directory or holds no readable file.
    """
    bag = Path(path)
    if not bag.is_dir():
        raise BagError(f'no such bag directory: {bag}')
    journal = read_journal(bag)
    if not force and (bag / meta.METADATA).is_file() and not (bag / JOURNAL).exists() \
            and not (bag / OPEN_DIR).exists():
        try:
            document = yaml.safe_load((bag / meta.METADATA).read_text(encoding='utf-8'))
            storage = document['rosbag2_bagfile_information']['storage_identifier']
            with Reader(bag) as reader:
                count = sum(1 for _ in reader.messages())
            # fewer than the metadata counts: some file's connections do not match it
            if count == document['rosbag2_bagfile_information']['message_count']:
                return RepairReport(bag, storage, messages=count, was_whole=True)
        except Exception:  # noqa: B902 - any failure to read means: rebuild it
            pass
    storage = journal['storage'] or _guess_storage(bag)
    if storage is None:
        raise BagError(f'{bag} holds no .mcap or .db3 file: nothing to repair')
    report = RepairReport(bag, storage)
    typestore = get_typestore(Stores.ROS2_JAZZY)
    for torn in sorted((bag / OPEN_DIR).glob(f'*/*{meta.STORAGES[storage][0]}')):
        report.salvaged += _salvage(torn, bag / torn.name, storage)

    # the journal's QoS is the last word; without one (a closed bag), metadata.yaml's
    topics = dict(journal['topics']) or _metadata_topics(bag)
    splits = []
    for file in _storage_files(bag, storage):
        try:
            split, found = _scan(file, typestore)
        except Exception as error:  # noqa: B902 - rosbags, sqlite3, OS: all mean unreadable
            report.dropped.append(f'{file.name} ({_one_line(error)})')
            continue
        for topic in found:
            topics.setdefault(topic.name, topic)
        if any(split.counts.get(t.name) and t.qos != topics[t.name].qos for t in found):
            try:
                rewrite.conform(file, topics)
            except Exception as error:  # noqa: B902 - as unreadable: the file is left out
                report.dropped.append(f'{file.name} ({_one_line(error)})')
                continue
        splits.append(split)
        report.files.append(file.name)
    if not splits and not topics:
        raise BagError(f'{bag}: no readable {storage} file left'
                       + (f' ({"; ".join(report.dropped)})' if report.dropped else ''))
    if not splits:
        # Killed before its first split closed: an empty bag of the journal's topics.
        splits.append(_empty_split(bag, journal['stem'], storage, topics.values()))
        report.files.append(splits[-1].path)
    report.messages = sum(s.count for s in splits)
    custom = {'writer': 'crawler_ros.bag', 'repaired': 'true'}
    if report.dropped:
        custom['dropped_files'] = ', '.join(d.split(' ', 1)[0] for d in report.dropped)
    meta.write(bag, meta.build(storage, list(topics.values()), splits, custom))
    if (bag / JOURNAL).exists():
        os.unlink(bag / JOURNAL)
    shutil.rmtree(bag / OPEN_DIR, ignore_errors=True)
    return report


def _metadata_topics(bag: Path) -> dict:
    """Return the TopicRecords of an existing metadata.yaml, or {} if it does not read."""
    try:
        document = yaml.safe_load((bag / meta.METADATA).read_text(encoding='utf-8'))
        entries = document['rosbag2_bagfile_information']['topics_with_message_count']
        records = [meta.TopicRecord(
            t['name'], t['type'], t.get('type_description_hash', ''),
            meta.qos_from_dicts(t.get('offered_qos_profiles')),
            t.get('serialization_format', 'cdr'))
            for t in (entry['topic_metadata'] for entry in entries)]
    except Exception:  # noqa: B902 - missing, torn or foreign: rebuild from the files
        return {}
    return {record.name: record for record in records}


def _empty_split(bag: Path, stem: str, storage: str, topics) -> meta.SplitRecord:
    suffix, plugin = meta.STORAGES[storage]
    name = f'{stem}_0'
    while (bag / f'{name}{suffix}').exists():
        name += '_'
    work = bag / OPEN_DIR / f'{name}.empty'
    shutil.rmtree(work, ignore_errors=True)
    writer = Writer(work, version=meta.VERSION, storage_plugin=plugin)
    writer.open()
    typestore = get_typestore(Stores.ROS2_JAZZY)
    for topic in topics:
        if topic.msgtype in typestore.fielddefs:
            writer.add_connection(topic.name, topic.msgtype, typestore=typestore,
                                  serialization_format=topic.serialization_format,
                                  offered_qos_profiles=list(topic.qos))
    writer.close()
    os.replace(work / f'{work.name}{suffix}', bag / f'{name}{suffix}')
    return meta.SplitRecord(f'{name}{suffix}', 0, 0, 0, {})


def _one_line(error: BaseException) -> str:
    return ' '.join(str(error).split()) or type(error).__name__


def _guess_storage(bag: Path) -> Optional[str]:
    for name, (suffix, _) in meta.STORAGES.items():
        if any(bag.glob(f'*{suffix}')) or any(bag.glob(f'{OPEN_DIR}/*/*{suffix}')):
            return name
    return None


def _storage_files(bag: Path, storage: Optional[str]) -> list:
    """Return the storage files of the bag in split order (`<stem>_<i>.<ext>` by i)."""
    suffixes = [meta.STORAGES[storage][0]] if storage else [s for s, _ in
                                                            meta.STORAGES.values()]
    files = [p for s in suffixes for p in bag.glob(f'*{s}') if p.is_file()]

    def key(path: Path):
        match = re.search(r'_(\d+)$', path.stem)
        return (int(match.group(1)) if match else -1, path.name)
    return sorted(files, key=key)


def _scan(file: Path, typestore) -> tuple:
    """Read a storage file through; return its SplitRecord and TopicRecords."""
    counts = {}
    start = end = None
    with Reader(file) as reader:
        for connection, timestamp, _ in reader.messages():
            counts[connection.topic] = counts.get(connection.topic, 0) + 1
            start = timestamp if start is None else min(start, timestamp)
            end = timestamp if end is None else max(end, timestamp)
        topics = [meta.TopicRecord(c.topic, c.msgtype,
                                   c.digest or rewrite.connection_hash(c, typestore),
                                   tuple(c.ext.offered_qos_profiles),
                                   c.ext.serialization_format)
                  for c in reader.connections]
    count = sum(counts.values())
    return meta.SplitRecord(file.name, start or 0, end or 0, count, counts), topics


# -- the split that was open at the kill -----------------------------------------------

def _salvage(torn: Path, target: Path, storage: str) -> int:
    """Move what can be read of an open split beside metadata.yaml; count what was kept."""
    if target.exists():
        return 0  # closed and moved already; `.open/` is a leftover
    if storage == 'sqlite3':
        return _salvage_sqlite3(torn, target)
    try:
        with Reader(torn) as reader:
            count = reader.message_count
        os.replace(torn, target)  # killed between close and move: the file is complete
        return count
    except Exception:  # noqa: B902 - torn: salvage its complete chunks below
        pass
    schemas, channels, messages = _scan_torn_mcap(torn.read_bytes())
    if not messages:
        return 0
    work = torn.parent.with_name(torn.parent.name + '.salvage')
    shutil.rmtree(work, ignore_errors=True)
    writer = Writer(work, version=meta.VERSION, storage_plugin=meta.STORAGES['mcap'][1])
    writer.open()
    typestore = get_typestore(Stores.ROS2_JAZZY)
    connections = {}
    for cid, (schema_id, topic, encoding, qos) in channels.items():
        name, _, data = schemas.get(schema_id, ('', '', ''))
        if not name:
            continue
        try:
            rihs01 = (typestore.hash_rihs01(name) if name in typestore.fielddefs else
                      _hash_of_definition(name, data))
        except Exception:  # noqa: B902 - unusable channel: its messages are dropped
            continue
        connections[cid] = writer.add_connection(
            topic, name, msgdef=data, rihs01=rihs01, serialization_format=encoding,
            offered_qos_profiles=list(meta.qos_from_dicts(qos)))
    kept = 0
    for cid, timestamp, data in messages:
        if cid in connections:
            writer.write(connections[cid], timestamp, data)
            kept += 1
    writer.close()
    os.replace(work / f'{work.name}.mcap', target)
    shutil.rmtree(work, ignore_errors=True)
    return kept


def _hash_of_definition(msgtype: str, definition: str) -> str:
    store = get_typestore(Stores.ROS2_JAZZY)
    store.register(get_types_from_msg(definition, msgtype))
    return store.hash_rihs01(msgtype)


def _salvage_sqlite3(torn: Path, target: Path) -> int:
    # A read-write open rolls a hot journal back, leaving what was committed.
    try:
        connection = sqlite3.connect(torn)
        try:
            count = connection.execute('SELECT count(*) FROM messages').fetchone()[0]
        finally:
            connection.close()
    except sqlite3.Error:
        return 0
    if not count:
        return 0
    os.replace(torn, target)
    return count


def _scan_torn_mcap(data: bytes) -> tuple:
    """Return schemas, channels and messages of the complete records of a torn MCAP."""
    schemas, channels, messages = {}, {}, []
    if not data.startswith(_MAGIC):
        return schemas, channels, messages

    def records(buffer: bytes, pos: int):
        while pos + 9 <= len(buffer):
            op = buffer[pos]
            (length,) = struct.unpack_from('<Q', buffer, pos + 1)
            end = pos + 9 + length
            if end > len(buffer):
                return  # torn here
            yield op, buffer[pos + 9:end]
            pos = end

    def string(body: bytes, pos: int) -> tuple:
        (length,) = struct.unpack_from('<I', body, pos)
        return body[pos + 4:pos + 4 + length].decode(), pos + 4 + length

    def handle(op: int, body: bytes):
        if op == 0x03:
            (sid,) = struct.unpack_from('<H', body, 0)
            name, pos = string(body, 2)
            encoding, pos = string(body, pos)
            text, _ = string(body, pos)
            schemas[sid] = (name, encoding, text)
        elif op == 0x04:
            cid, sid = struct.unpack_from('<HH', body, 0)
            topic, pos = string(body, 4)
            encoding, pos = string(body, pos)
            (size,) = struct.unpack_from('<I', body, pos)
            pos, end, qos = pos + 4, pos + 4 + size, ''
            while pos < end:
                key, pos = string(body, pos)
                value, pos = string(body, pos)
                if key == 'offered_qos_profiles':
                    qos = value
            channels[cid] = (sid, topic, encoding, qos)
        elif op == 0x05:
            cid, _, log_time, _ = struct.unpack_from('<HIQQ', body, 0)
            messages.append((cid, log_time, body[22:]))
        elif op == 0x06:
            compression, pos = string(body, 28)
            (size,) = struct.unpack_from('<Q', body, pos)
            if compression == '' and pos + 8 + size <= len(body):
                for inner_op, inner in records(body[pos + 8:pos + 8 + size], 0):
                    handle(inner_op, inner)

    for op, body in records(data, 8):
        try:
            handle(op, body)
        except (struct.error, UnicodeDecodeError):
            break
    messages.sort(key=lambda m: m[1])
    return schemas, channels, messages
