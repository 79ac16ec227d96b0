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
The rosbag2 metadata (version 9, as Jazzy writes it) built from what a bag's files hold.

Also the names of the bag's layout every module shares (storages, metadata.yaml, the
journal, the open file's directory); like rosbags' metadata, this imports no writer.

Version 9 stores `offered_qos_profiles` in metadata.yaml as a YAML sequence of QoS maps with
lower-case enum names (rosbag2's yaml.hpp, `version >= 9`); inside the storage files (MCAP
channel metadata, the sqlite3 `topics` table) the same sequence is a YAML string
(`qos_to_yaml`).
"""

from dataclasses import dataclass, field
import os
from pathlib import Path
from typing import Any, Dict, Optional, Sequence, Tuple, Union

from rosbags.interfaces import Qos
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2.metadata import dump_qos_v9, parse_qos
import yaml

VERSION = 9
# storage identifier -> (file suffix, rosbags plugin)
STORAGES = {
    'mcap': ('.mcap', StoragePlugin.MCAP),
    'sqlite3': ('.db3', StoragePlugin.SQLITE3),
}
METADATA = 'metadata.yaml'
# The crash-safe layout beside it (crawler_ros.bag.writer): the append-only journal of
# topics and closed files, and the directory of the file being written.
JOURNAL = '.journal.jsonl'
OPEN_DIR = '.open'
JOURNAL_FORMAT = 1


@dataclass(frozen=True)
class TopicRecord:
    """One recorded topic: its type, type hash and the QoS its publishers offered."""

    name: str
    msgtype: str
    rihs01: str
    qos: tuple = ()
    serialization_format: str = 'cdr'

    def to_json(self) -> dict:
        """Return a JSON-able dict (the journal's form)."""
        return {'name': self.name, 'type': self.msgtype, 'hash': self.rihs01,
                'qos': qos_to_dicts(self.qos), 'format': self.serialization_format}

    @classmethod
    def from_json(cls, record: dict) -> 'TopicRecord':
        """Return the inverse of `to_json`."""
        return cls(record['name'], record['type'], record.get('hash', ''),
                   qos_from_dicts(record.get('qos', [])), record.get('format', 'cdr'))


@dataclass(frozen=True)
class SplitRecord:
    """One closed storage file of a bag: name, time span and message counts per topic."""

    path: str
    start_ns: int
    end_ns: int
    count: int
    counts: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        """Return a JSON-able dict (the journal's form)."""
        return {'path': self.path, 'start': self.start_ns, 'end': self.end_ns,
                'count': self.count, 'counts': dict(self.counts)}

    @classmethod
    def from_json(cls, record: dict) -> 'SplitRecord':
        """Return the inverse of `to_json`."""
        return cls(record['path'], int(record['start']), int(record['end']),
                   int(record['count']), {k: int(v) for k, v in record['counts'].items()})


def qos_to_dicts(profiles: Sequence[Qos]) -> list:
    """Return QoS profiles as the version 9 YAML maps."""
    return [dict(d) for d in dump_qos_v9(list(profiles))]


def qos_from_dicts(dicts: Union[str, Sequence[Dict[str, Any]], None]) -> Tuple[Qos, ...]:
    """Return the inverse of `qos_to_dicts` (also reads the YAML string of older versions)."""
    return tuple(parse_qos(dicts)) if dicts else ()


def qos_to_yaml(profiles: Sequence[Qos]) -> str:
    """Return QoS profiles as the YAML string of a storage file (as rosbags writes it)."""
    return yaml.safe_dump(qos_to_dicts(profiles), sort_keys=False,
                          default_flow_style=False).strip()


def storage_of(path: Path) -> Optional[str]:
    """Return the storage identifier of a storage file from its suffix, or None."""
    for name, (suffix, _) in STORAGES.items():
        if path.suffix == suffix:
            return name
    return None


def build(storage: str, topics: Sequence[TopicRecord], splits: Sequence[SplitRecord],
          custom_data: Optional[dict] = None) -> dict:
    """Return the metadata.yaml document of a bag made of `splits`, in this order."""
    counts = {t.name: 0 for t in topics}
    for split in splits:
        for name, count in split.counts.items():
            counts[name] = counts.get(name, 0) + count
    filled = [s for s in splits if s.count]
    start = min((s.start_ns for s in filled), default=0)
    end = max((s.end_ns for s in filled), default=0)
    return {'rosbag2_bagfile_information': {
        'version': VERSION,
        'storage_identifier': storage,
        'duration': {'nanoseconds': end - start},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': sum(s.count for s in splits),
        'topics_with_message_count': [
            {'topic_metadata': {
                'name': t.name,
                'type': t.msgtype,
                'serialization_format': t.serialization_format,
                'offered_qos_profiles': qos_to_dicts(t.qos),
                'type_description_hash': t.rihs01,
            }, 'message_count': counts.get(t.name, 0)}
            for t in topics],
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [s.path for s in splits],
        'files': [
            {'path': s.path,
             'starting_time': {'nanoseconds_since_epoch': s.start_ns if s.count else 0},
             'duration': {'nanoseconds': s.end_ns - s.start_ns if s.count else 0},
             'message_count': s.count}
            for s in splits],
        'custom_data': {k: str(v) for k, v in (custom_data or {}).items()},
        'ros_distro': 'jazzy',
    }}


def file_document(storage: str, topics: Sequence[TopicRecord], split: SplitRecord,
                  custom_data: Optional[dict] = None) -> dict:
    """Return the metadata of one storage file, as rosbag2 writes it into an MCAP file."""
    return build(storage, topics, [split], custom_data)['rosbag2_bagfile_information']


def write(bag: Path, document: dict) -> Path:
    """Write metadata.yaml atomically: a reader sees the old file or the whole new one."""
    target = Path(bag) / METADATA
    tmp = target.with_name(METADATA + '.tmp')
    with open(tmp, 'w', encoding='utf-8') as stream:
        yaml.safe_dump(document, stream, sort_keys=False, default_flow_style=False)
        stream.flush()
        os.fsync(stream.fileno())
    os.replace(tmp, target)
    return target
