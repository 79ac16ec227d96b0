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
Rewriting a storage file in place, apart from writing a bag: connections given new QoS.

rosbags reads a file's messages only through connections equal to metadata.yaml's, QoS
included; the writer (a topic's offered QoS learnt late) and the repair (a bag whose
metadata was rebuilt) both bring a file's connections in line with the bag's final word.
"""

import os
from pathlib import Path
import shutil
from typing import Optional

from crawler_ros.bag import metadata as meta
from crawler_ros.bag import storage as files
from crawler_ros.bag.metadata import OPEN_DIR
from rosbags.interfaces import Connection
from rosbags.rosbag2 import Reader
from rosbags.typesys import get_types_from_msg, get_typestore, Stores
from rosbags.typesys.store import Typestore


def conform(file: Path, topics: dict, custom_data: Optional[dict] = None) -> None:
    """
    Rewrite a storage file so that its connections carry the offered QoS of `topics`.

    `topics` maps topic names to TopicRecords (the bag's final word). rosbags reads a
    file's messages only through connections equal to metadata.yaml's, QoS included, so a
    file written before a topic's offered QoS was known would otherwise read as empty.
    The new file replaces the old one atomically; messages keep their order and bytes.
    `custom_data` goes into the rosbag2 record of a rewritten MCAP file.
    """
    work = file.parent / OPEN_DIR / f'{file.stem}.conform'
    shutil.rmtree(work, ignore_errors=True)
    typestore = get_typestore(Stores.ROS2_JAZZY)
    out = files.create(work, meta.storage_of(file))
    try:
        with Reader(file) as reader:
            for c in reader.connections:
                known = topics.get(c.topic)
                qos = known.qos if known is not None else tuple(c.ext.offered_qos_profiles)
                rihs01 = (c.digest or (known.rihs01 if known is not None else '')
                          or connection_hash(c, typestore))
                out.add_connection(meta.TopicRecord(c.topic, c.msgtype, rihs01, qos,
                                                    c.ext.serialization_format),
                                   c.msgdef.data)
            for connection, timestamp, data in reader.messages():
                out.write(connection.topic, timestamp, data)
        out.close(custom_data or {'writer': 'crawler_ros.bag'})
    except BaseException:
        files.remove(out)
        raise
    os.replace(out.path, file)
    shutil.rmtree(work, ignore_errors=True)


def connection_hash(connection: Connection, typestore: Typestore) -> str:
    """Return the RIHS01 of a connection's type, from the Jazzy store or its definition."""
    if connection.msgtype not in typestore.fielddefs and connection.msgdef.data:
        try:
            typestore.register(get_types_from_msg(connection.msgdef.data, connection.msgtype))
        except Exception:  # noqa: B902 - an unparsable definition: no hash then
            return ''
    try:
        return typestore.hash_rihs01(connection.msgtype)
    except Exception:  # noqa: B902
        return ''
