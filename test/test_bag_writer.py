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

"""The crash-safe bag writer, repair and reader, offline (no rclpy), in tmp_path."""

import os
from pathlib import Path

from crawler_ros.bag import BagError, BagWriter, read_messages, read_raw, repair, summary
from crawler_ros.bag.metadata import qos_from_dicts
from crawler_ros.bag.writer import JOURNAL, OPEN_DIR
import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.interfaces import QosDurability, QosReliability
from rosbags.rosbag2 import Reader
from rosbags.typesys import get_typestore, Stores
import yaml

STORE = get_typestore(Stores.ROS2_JAZZY)
STORAGES = ['mcap', 'sqlite3']
SUFFIX = {'mcap': '.mcap', 'sqlite3': '.db3'}
INFINITE = {'sec': 9223372036, 'nsec': 854775807}
LATCHED = qos_from_dicts([{
    'history': 'unknown', 'depth': 0, 'reliability': 'reliable',
    'durability': 'transient_local', 'deadline': INFINITE, 'lifespan': INFINITE,
    'liveliness': 'automatic', 'liveliness_lease_duration': INFINITE,
    'avoid_ros_namespace_conventions': False}])
STREAM = qos_from_dicts([{
    'history': 'unknown', 'depth': 0, 'reliability': 'best_effort', 'durability': 'volatile',
    'deadline': INFINITE, 'lifespan': INFINITE, 'liveliness': 'automatic',
    'liveliness_lease_duration': INFINITE, 'avoid_ros_namespace_conventions': False}])


def string(text: str) -> bytes:
    msg = STORE.types['std_msgs/msg/String'](data=text)
    return bytes(STORE.serialize_cdr(msg, 'std_msgs/msg/String'))


def joint_state(seq: int) -> bytes:
    types = STORE.types
    header = types['std_msgs/msg/Header'](
        stamp=types['builtin_interfaces/msg/Time'](sec=seq, nanosec=0), frame_id='')
    msg = types['sensor_msgs/msg/JointState'](
        header=header, name=['segment_0'], position=np.array([seq * 0.5]),
        velocity=np.array([0.0]), effort=np.array([], dtype=np.float64))
    return bytes(STORE.serialize_cdr(msg, 'sensor_msgs/msg/JointState'))


class FakeClock:
    """A monotonic clock that the test moves by hand."""

    def __init__(self):
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def record(path: Path, storage: str, seconds: int = 5, rate: int = 20, close: bool = True):
    """Write `seconds` of a 20 Hz JointState stream and one latched String."""
    clock = FakeClock()
    writer = BagWriter(path, storage, clock=clock).open()
    writer.add_topic('/crawler/gait', 'std_msgs/msg/String', LATCHED)
    writer.add_topic('/crawler/setpoints', 'sensor_msgs/msg/JointState', STREAM)
    writer.write('/crawler/gait', 1_000_000_000, string('{"type": "breathing"}'))
    for seq in range(seconds * rate):
        clock.now = seq / rate
        writer.write('/crawler/setpoints', 1_000_000_000 + seq * 1_000_000_000 // rate,
                     joint_state(seq))
    if close:
        writer.close()
    return writer


@pytest.mark.parametrize('storage', STORAGES)
def test_round_trip(tmp_path, storage):
    bag = tmp_path / 'bag'
    writer = record(bag, storage)
    files = sorted(p.name for p in bag.iterdir())
    # split about once a second: five splits for five seconds, no journal left behind
    assert files == sorted([f'bag_{i}{SUFFIX[storage]}' for i in range(5)] + ['metadata.yaml'])
    assert len(writer.splits) == 5

    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9
    assert info['storage_identifier'] == storage
    assert info['relative_file_paths'] == [f'bag_{i}{SUFFIX[storage]}' for i in range(5)]
    assert [f['path'] for f in info['files']] == info['relative_file_paths']
    assert sum(f['message_count'] for f in info['files']) == info['message_count'] == 101
    assert info['starting_time']['nanoseconds_since_epoch'] == 1_000_000_000
    assert info['duration']['nanoseconds'] == 99 * 50_000_000
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    gait = topics['/crawler/gait']['topic_metadata']
    assert gait['type'] == 'std_msgs/msg/String'
    assert gait['serialization_format'] == 'cdr'
    assert gait['type_description_hash'] == STORE.hash_rihs01('std_msgs/msg/String')
    assert gait['offered_qos_profiles'][0]['durability'] == 'transient_local'
    assert gait['offered_qos_profiles'][0]['reliability'] == 'reliable'
    assert topics['/crawler/setpoints']['message_count'] == 100

    # rosbags reads it as any rosbag2 bag, with the offered QoS
    with AnyReader([bag], default_typestore=STORE) as reader:
        seqs = [reader.deserialize(raw, c.msgtype).header.stamp.sec
                for c, _, raw in reader.messages()
                if c.topic == '/crawler/setpoints']
        latched = next(c for c in reader.connections if c.topic == '/crawler/gait')
        assert latched.ext.offered_qos_profiles[0].durability == QosDurability.TRANSIENT_LOCAL
        assert latched.ext.offered_qos_profiles[0].reliability == QosReliability.RELIABLE
    assert seqs == list(range(100))

    # and so does our reader API
    got = list(read_messages(bag, ['/crawler/gait']))
    assert [(t, m.data) for t, _, _, m in got] == [('/crawler/gait', '{"type": "breathing"}')]
    raw = list(read_raw(bag))
    assert len(raw) == 101 and raw[1][3] == joint_state(0)
    assert [r[2] for r in raw] == sorted(r[2] for r in raw)
    assert summary(bag).topic('/crawler/setpoints').count == 100


@pytest.mark.parametrize('storage', STORAGES)
def test_empty_bag_is_still_a_bag(tmp_path, storage):
    writer = BagWriter(tmp_path / 'empty', storage).open()
    writer.add_topic('/crawler/gait', 'std_msgs/msg/String', LATCHED)
    writer.close()
    with Reader(tmp_path / 'empty') as reader:
        assert reader.message_count == 0
        assert [c.topic for c in reader.connections] == ['/crawler/gait']


@pytest.mark.parametrize('storage', STORAGES)
def test_repair_after_a_kill(tmp_path, storage):
    bag = tmp_path / 'bag'
    # "kill": the writer is dropped without close(), the last split still open
    writer = record(bag, storage, seconds=3, close=False)
    os.close(writer._journal_fd)
    assert not (bag / 'metadata.yaml').exists()
    with pytest.raises(BagError, match='crawler bag repair'):
        summary(bag)
    report = repair(bag)
    assert not report.was_whole
    assert not (bag / JOURNAL).exists() and not (bag / OPEN_DIR).exists()
    seqs = [m.header.stamp.sec for _, _, _, m in read_messages(bag, ['/crawler/setpoints'])]
    # every closed split survived: seconds 0 and 1 (the open one, second 2, is lost)
    assert seqs == list(range(len(seqs)))
    assert 40 <= len(seqs) < 60
    assert report.messages == len(seqs) + 1
    with Reader(bag) as reader:
        gait = next(c for c in reader.connections if c.topic == '/crawler/gait')
        assert gait.ext.offered_qos_profiles == list(LATCHED)
    assert repair(bag).was_whole


def test_repair_salvages_complete_mcap_chunks(tmp_path):
    # rosbags flushes an MCAP chunk every MiB: those of the open split are kept
    bag = tmp_path / 'bag'
    writer = BagWriter(bag, 'mcap', clock=FakeClock()).open()
    writer.add_topic('/big', 'std_msgs/msg/String', STREAM)
    payload = 'x' * 100_000
    for i in range(25):
        writer.write('/big', 1_000 + i, string(f'{i:04d}{payload}'))
    os.close(writer._journal_fd)
    report = repair(bag)
    assert report.salvaged >= 10
    texts = [m.data[:4] for _, _, _, m in read_messages(bag)]
    assert texts == [f'{i:04d}' for i in range(len(texts))]
    assert len(texts) == report.salvaged


@pytest.mark.parametrize('storage', STORAGES)
def test_truncated_file_is_one_clear_error_and_repair_drops_it(tmp_path, storage):
    bag = tmp_path / 'bag'
    record(bag, storage, seconds=3)
    victim = bag / f'bag_1{SUFFIX[storage]}'
    with Reader(victim) as reader:
        in_victim = {STORE.deserialize_cdr(raw, c.msgtype).header.stamp.sec
                     for c, _, raw in reader.messages()}
    victim.write_bytes(victim.read_bytes()[:victim.stat().st_size // 2])
    with pytest.raises(BagError) as error:
        list(read_raw(bag))
    assert '\n' not in str(error.value) and 'bag' in str(error.value)
    report = repair(bag)
    assert [d.split(' ')[0] for d in report.dropped] == [victim.name]
    seqs = [m.header.stamp.sec for _, _, _, m in read_messages(bag, ['/crawler/setpoints'])]
    assert in_victim and sorted(seqs) == sorted(set(range(60)) - in_victim)


def test_reader_errors(tmp_path):
    with pytest.raises(BagError, match='no such bag'):
        summary(tmp_path / 'missing')
    (tmp_path / 'plain').mkdir()
    with pytest.raises(BagError, match='no metadata.yaml'):
        list(read_raw(tmp_path / 'plain'))
    record(tmp_path / 'bag', 'mcap', seconds=1)
    with pytest.raises(BagError, match='not in bag'):
        list(read_messages(tmp_path / 'bag', ['/nope']))


def test_writer_refuses_misuse(tmp_path):
    with pytest.raises(BagError, match='unknown storage'):
        BagWriter(tmp_path / 'x', 'rosbag1')
    (tmp_path / 'exists').mkdir()
    with pytest.raises(BagError, match='exists already'):
        BagWriter(tmp_path / 'exists').open()
    writer = BagWriter(tmp_path / 'bag').open()
    with pytest.raises(BagError, match='unknown message type'):
        writer.add_topic('/x', 'no_such_msgs/msg/Nothing')
    writer.add_topic('/s', 'std_msgs/msg/String')
    with pytest.raises(BagError, match='recorded as std_msgs/msg/String'):
        writer.add_topic('/s', 'sensor_msgs/msg/JointState')
    with pytest.raises(BagError, match='not added'):
        writer.write('/other', 1, b'')
    writer.close()
    writer.close()  # idempotent


@pytest.mark.parametrize('storage', STORAGES)
def test_close_after_an_interrupted_write_repairs(tmp_path, storage):
    # Ctrl-C can land inside write(): close() then treats the open split as torn
    bag = tmp_path / 'bag'
    writer = record(bag, storage, seconds=3, close=False)
    writer._busy = True
    assert writer.close() == bag
    assert (bag / 'metadata.yaml').is_file() and not (bag / JOURNAL).exists()
    seqs = [m.header.stamp.sec for _, _, _, m in read_messages(bag, ['/crawler/setpoints'])]
    # the open split was consistent after all: closed in place, repair kept it
    assert seqs == list(range(60))
