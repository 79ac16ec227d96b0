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
Make a killed bag whole again: metadata.yaml rebuilt from every file that reached disk.

The journal (its layout in `crawler_ros.bag.metadata`) gives the topics, their offered QoS
and the order of the files; the files themselves are the truth for what they hold: each is
read through (rosbags' own reader). The file that was open at the kill is moved beside
the others first. An MCAP file that does not read (never closed, or cut short) is
recovered by the `mcap` library's StreamReader, which yields every record up to the last
complete chunk (CRCs checked), and rewritten whole (summary, indexes) by the `mcap`
library's writer; a sqlite3 file keeps what was committed (rosbags commits at close, so
the open one usually holds nothing). Then the journal and `.open/` are removed.
"""

from dataclasses import dataclass, field
import json
import os
from pathlib import Path
import re
import shutil
import sqlite3
from typing import BinaryIO, Iterator, Optional, Tuple, Union

from crawler_ros.bag import metadata as meta
from crawler_ros.bag import rewrite, storage as files
from crawler_ros.bag.errors import BagError
from crawler_ros.bag.metadata import JOURNAL, OPEN_DIR
from mcap.records import Channel, McapRecord, Message, Schema
from mcap.stream_reader import StreamReader
from rosbags.rosbag2 import Reader
from rosbags.typesys import get_types_from_msg, get_typestore, Stores
from rosbags.typesys.store import Typestore
import yaml


# custom_data of a repaired bag, and of each file the repair rewrites
REPAIRED = {'writer': 'crawler_ros.bag', 'repaired': 'true'}


@dataclass
class RepairReport:
    """What `repair` found and did."""

    path: Path
    storage: str
    files: list = field(default_factory=list)
    dropped: list = field(default_factory=list)
    recovered: list = field(default_factory=list)  # MCAP files rewritten from their chunks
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
            text += f', {self.salvaged} salvaged from the file open at the kill'
        if self.recovered:
            text += f' (complete chunks recovered from {", ".join(self.recovered)})'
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


def repair(path: Union[str, Path], *, force: bool = False) -> RepairReport:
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
    unclosed = _take_open_files(bag, storage)

    # the journal's QoS is the last word; without one (a closed bag), metadata.yaml's
    topics = dict(journal['topics']) or _metadata_topics(bag)
    splits = []
    for file in _storage_files(bag, storage):
        try:
            split, found = _read_or_recover(file, storage, typestore, report,
                                            file.name in unclosed)
        except Exception as error:  # noqa: B902 - rosbags, mcap, sqlite3, OS: unreadable
            report.dropped.append(f'{file.name} ({_one_line(error)})')
            continue
        if split is None:
            continue  # never closed, and no complete chunk in it
        if file.name in unclosed:
            report.salvaged += split.count
        for topic in found:
            topics.setdefault(topic.name, topic)
        if any(split.counts.get(t.name) and t.qos != topics[t.name].qos for t in found):
            try:
                rewrite.conform(file, topics, REPAIRED)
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
    custom = dict(REPAIRED)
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
    name = f'{stem}_0'
    while (bag / f'{name}{meta.STORAGES[storage][0]}').exists():
        name += '_'
    work = bag / OPEN_DIR / name
    shutil.rmtree(work, ignore_errors=True)
    file = files.create(work, storage)
    typestore = get_typestore(Stores.ROS2_JAZZY)
    for topic in topics:
        if topic.msgtype in typestore.fielddefs:
            msgdef, _ = typestore.generate_msgdef(topic.msgtype, ros_version=2)
            file.add_connection(topic, msgdef)
    file.close(REPAIRED)
    os.replace(file.path, bag / file.path.name)
    return meta.SplitRecord(file.path.name, 0, 0, 0, {})


def _one_line(error: BaseException) -> str:
    return ' '.join(str(error).split()) or type(error).__name__


def _guess_storage(bag: Path) -> Optional[str]:
    for name, (suffix, _) in meta.STORAGES.items():
        if any(bag.glob(f'*{suffix}')) or any(bag.glob(f'{OPEN_DIR}/*/*{suffix}')):
            return name
    return None


def _storage_files(bag: Path, storage: Optional[str]) -> list:
    """Return the storage files of the bag in order (`<stem>_<i>.<ext>` by i)."""
    suffixes = [meta.STORAGES[storage][0]] if storage else [s for s, _ in
                                                            meta.STORAGES.values()]
    found = [p for s in suffixes for p in bag.glob(f'*{s}') if p.is_file()]

    def key(path: Path) -> Tuple[int, str]:
        """Sort by the index i of `<stem>_<i>`, then by name (-1: no index)."""
        match = re.search(r'_(\d+)$', path.stem)
        return (int(match.group(1)) if match else -1, path.name)
    return sorted(found, key=key)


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


# -- files never closed --------------------------------------------------------------

def _take_open_files(bag: Path, storage: str) -> set:
    """Move the files of `.open/` beside the others; return the names of those moved."""
    moved = set()
    for torn in sorted((bag / OPEN_DIR).glob(f'*/*{meta.STORAGES[storage][0]}')):
        target = bag / torn.name
        if torn.stem != torn.parent.name or not re.search(r'_\d+$', torn.stem):
            continue  # a work file of a rewrite (`.conform`, `.recover`), not a bag file
        if target.exists():
            continue  # closed and moved already; `.open/` is a leftover
        if storage == 'sqlite3' and not _committed(torn):
            continue
        os.replace(torn, target)
        moved.add(target.name)
    return moved


def _committed(torn: Path) -> int:
    """Count what a sqlite3 file left open holds: a read-write open rolls a hot journal back."""
    try:
        connection = sqlite3.connect(torn)
        try:
            return connection.execute('SELECT count(*) FROM messages').fetchone()[0]
        finally:
            connection.close()
    except sqlite3.Error:
        return 0


def _read_or_recover(file: Path, storage: str, typestore, report: 'RepairReport',
                     unclosed: bool) -> tuple:
    """
    Read a file through; an MCAP file that does not read is recovered first.

    Returns its SplitRecord and TopicRecords, or (None, []) for a file left open at the
    kill without a complete chunk (removed). Raises what reading raises for a file that
    stays unreadable.
    """
    try:
        return _scan(file, typestore)
    except Exception:  # noqa: B902 - rosbags refuses it: recover, or report it unreadable
        if storage != 'mcap' or not recover_mcap(file, typestore):
            if not unclosed:
                raise
            file.unlink()
            return None, []
    report.recovered.append(file.name)
    return _scan(file, typestore)


def recover_mcap(file: Path, typestore: Optional[Typestore] = None) -> int:
    """
    Rewrite an MCAP file that was never closed (or was cut short) whole.

    The `mcap` library's StreamReader reads the file up to where it is torn, and yields
    every record of each complete chunk (their CRCs checked); the `mcap` library's writer
    writes them again, with summary and indexes, and the result replaces `file`.

    Args:
        file: the MCAP file.
        typestore: the type hashes of channels that carry none (files of other writers).

    Returns:
        The count of messages kept; with 0, `file` is left as it was.
    """
    typestore = typestore if typestore is not None else get_typestore(Stores.ROS2_JAZZY)
    work = file.parent / OPEN_DIR / f'{file.stem}.recover'
    shutil.rmtree(work, ignore_errors=True)
    out = files.create(work, 'mcap')
    schemas, channels = {}, {}
    try:
        with open(file, 'rb') as stream:
            for record in complete_records(stream):
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel) and record.schema_id in schemas:
                    topic = _topic_of(record, schemas[record.schema_id], typestore)
                    if topic is not None:
                        out.add_connection(topic, schemas[record.schema_id].data.decode())
                        channels[record.id] = topic.name
                elif isinstance(record, Message) and record.channel_id in channels:
                    out.write(channels[record.channel_id], record.log_time, record.data)
        kept = out.count
        if kept:
            out.close(REPAIRED)
            os.replace(out.path, file)
    finally:
        files.remove(out)
    return kept


def complete_records(stream: BinaryIO) -> Iterator[McapRecord]:
    """Yield the records of an MCAP stream up to where it is torn (StreamReader's)."""
    records = StreamReader(stream, validate_crcs=True).records
    while True:
        try:
            record = next(records)
        except Exception:  # noqa: B902 - the end, or torn or damaged here: the rest is lost
            return
        yield record


def _topic_of(channel: Channel, schema: Schema, typestore) -> Optional[meta.TopicRecord]:
    """Return the TopicRecord of a recovered channel, or None if its type is unusable."""
    rihs01 = channel.metadata.get('topic_type_hash', '')
    try:
        if not rihs01:
            rihs01 = (typestore.hash_rihs01(schema.name) if schema.name in typestore.fielddefs
                      else _hash_of_definition(schema.name, schema.data.decode()))
        qos = meta.qos_from_dicts(channel.metadata.get('offered_qos_profiles', ''))
    except Exception:  # noqa: B902 - an unparsable definition or QoS: its messages are dropped
        return None
    return meta.TopicRecord(channel.topic, schema.name, rihs01, qos, channel.message_encoding)


def _hash_of_definition(msgtype: str, definition: str) -> str:
    store = get_typestore(Stores.ROS2_JAZZY)
    store.register(get_types_from_msg(definition, msgtype))
    return store.hash_rihs01(msgtype)
