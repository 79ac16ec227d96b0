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
from mcap.reader import make_reader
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


def record(path: Path, storage: str, seconds: int = 5, rate: int = 20, close: bool = True,
           **options):
    """Write `seconds` of a 20 Hz JointState stream and one latched String."""
    clock = FakeClock()
    writer = BagWriter(path, storage, clock=clock, **options).open()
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


# One MCAP file per run; sqlite3, which rosbags commits only at close, a file per second.
FILES = {'mcap': 1, 'sqlite3': 5}


@pytest.mark.parametrize('storage', STORAGES)
def test_round_trip(tmp_path, storage):
    bag = tmp_path / 'bag'
    writer = record(bag, storage)
    files = sorted(p.name for p in bag.iterdir())
    names = [f'bag_{i}{SUFFIX[storage]}' for i in range(FILES[storage])]
    # no journal, no .open/ left behind
    assert files == sorted(names + ['metadata.yaml'])
    assert len(writer.splits) == FILES[storage]

    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9
    assert info['storage_identifier'] == storage
    assert info['relative_file_paths'] == names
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


def test_a_closed_mcap_bag_reads_whole_with_the_mcap_library(tmp_path, foxglove_read):
    bag = tmp_path / 'bag'
    record(bag, 'mcap')
    assert foxglove_read(bag) == 101
    with open(bag / 'bag_0.mcap', 'rb') as stream:
        reader = make_reader(stream)
        assert reader.get_header().profile == 'ros2'
        channels = {c.topic: c for c in reader.get_summary().channels.values()}
        # as rosbag2's MCAP plugin writes them
        gait = channels['/crawler/gait'].metadata
        assert gait['topic_type_hash'] == STORE.hash_rihs01('std_msgs/msg/String')
        assert qos_from_dicts(gait['offered_qos_profiles']) == LATCHED
        rosbag2 = next(m for m in reader.iter_metadata() if m.name == 'rosbag2')
    stored = yaml.safe_load(rosbag2.metadata['serialized_metadata'])
    assert stored['message_count'] == 101 and stored['relative_file_paths'] == ['bag_0.mcap']


def test_a_minute_is_one_file_with_a_chunk_a_second(tmp_path):
    # 60 s at 200 Hz, as a real-time run's setpoints; the clock moves with the stamps
    bag = tmp_path / 'bag'
    record(bag, 'mcap', seconds=60, rate=200)
    assert sorted(p.name for p in bag.iterdir()) == ['bag_0.mcap', 'metadata.yaml']
    with open(bag / 'bag_0.mcap', 'rb') as stream:
        chunks = make_reader(stream).get_summary().chunk_indexes
    spans = [(c.message_end_time - c.message_start_time) / 1e9 for c in chunks]
    # flushed once a second (the last chunk at close): no chunk spans more than a second
    # and one sample [s]
    assert 59 <= len(chunks) <= 61 and max(spans) <= 1.0 + 1 / 200, (len(chunks), max(spans))


def file_stamps(bag: Path) -> list:
    """Return the stamps [ns] of each file of a bag, in file order."""
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    stamps = []
    for name in info['relative_file_paths']:
        with Reader(bag / name) as reader:
            stamps.append([t for _, t, _ in reader.messages()])
    return stamps


def test_files_are_split_by_duration_as_rosbag2_does(tmp_path):
    # a file spans at most max_bag_duration: the message that would make it longer starts
    # the next one (rosbag2: split once `stamp - file start > max duration`)
    bag = tmp_path / 'bag'
    record(bag, 'mcap', max_bag_duration=2)
    stamps = file_stamps(bag)
    # stamps 1.00, 1.05, ... 5.95 s; the gait at 1.00 s
    assert [s[0] for s in stamps] == [1_000_000_000, 3_050_000_000, 5_100_000_000]
    assert [len(s) for s in stamps] == [42, 41, 18]
    assert [m.header.stamp.sec for _, _, _, m in read_messages(bag, ['/crawler/setpoints'])] \
        == list(range(100))


def test_files_are_split_by_size_as_rosbag2_does(tmp_path):
    # incompressible 5 kB images at 20 Hz, flushed once a second: 100 kB a chunk
    bag = tmp_path / 'bag'
    clock = FakeClock()
    limit, size, rate = 250_000, 5_000, 20
    rng = np.random.default_rng(7)
    image = STORE.types['sensor_msgs/msg/CompressedImage']
    writer = BagWriter(bag, 'mcap', clock=clock, max_bag_size=limit).open()
    writer.add_topic('/camera', 'sensor_msgs/msg/CompressedImage', STREAM)
    for seq in range(200):
        clock.now = seq / rate
        msg = image(header=STORE.types['std_msgs/msg/Header'](
            stamp=STORE.types['builtin_interfaces/msg/Time'](sec=seq, nanosec=0),
            frame_id=''), format='raw', data=rng.integers(0, 256, size, dtype=np.uint8))
        writer.write('/camera', seq * 50_000_000, bytes(STORE.serialize_cdr(
            msg, 'sensor_msgs/msg/CompressedImage')))
    writer.close()
    sizes = [(bag / s.path).stat().st_size for s in writer.splits]
    # a file closes once it is at the limit on disk (rosbag2: size >= max), so each but
    # the last is over it, by less than a second's chunk (20 images) and its summary:
    # three chunks a file, 61 images, and the last 17 in a fourth
    assert len(sizes) == 4
    assert all(limit <= s < limit + rate * size + 8_000 for s in sizes[:-1]), sizes
    seqs = [m.header.stamp.sec for _, _, _, m in read_messages(bag)]
    assert seqs == list(range(200))


@pytest.mark.parametrize('storage', STORAGES)
def test_empty_bag_is_still_a_bag(tmp_path, storage):
    writer = BagWriter(tmp_path / 'empty', storage).open()
    writer.add_topic('/crawler/gait', 'std_msgs/msg/String', LATCHED)
    writer.close()
    with Reader(tmp_path / 'empty') as reader:
        assert reader.message_count == 0
        assert [c.topic for c in reader.connections] == ['/crawler/gait']


@pytest.mark.parametrize('storage', STORAGES)
def test_repair_after_a_kill(tmp_path, storage, foxglove_read):
    bag = tmp_path / 'bag'
    # "kill": the writer is dropped without close(); what it had not flushed (MCAP) or
    # the file it had open (sqlite3) stays in the process, as a SIGKILL leaves it
    writer = record(bag, storage, seconds=3, close=False)
    os.close(writer._journal_fd)
    assert not (bag / 'metadata.yaml').exists()
    with pytest.raises(BagError, match='crawler bag repair'):
        summary(bag)
    report = repair(bag)
    assert not report.was_whole
    assert not (bag / JOURNAL).exists() and not (bag / OPEN_DIR).exists()
    seqs = [m.header.stamp.sec for _, _, _, m in read_messages(bag, ['/crawler/setpoints'])]
    # seconds 0 and 1 were made safe (MCAP: flushed chunks; sqlite3: closed files); the
    # last second, not yet, is lost: at most a second and a sample of the 3 s
    assert seqs == list(range(len(seqs)))
    assert 40 <= len(seqs) < 60
    assert report.messages == len(seqs) + 1
    with Reader(bag) as reader:
        gait = next(c for c in reader.connections if c.topic == '/crawler/gait')
        assert gait.ext.offered_qos_profiles == list(LATCHED)
    if storage == 'mcap':
        assert report.salvaged == report.messages and report.recovered == ['bag_0.mcap']
        assert foxglove_read(bag) == report.messages
    assert repair(bag).was_whole
    writer._split.file.abort()  # the abandoned writer's file, closed before GC flushes it


def test_repair_keeps_every_flushed_chunk(tmp_path, foxglove_read):
    # what was flushed before the kill is kept, all of it; what came after is lost
    bag = tmp_path / 'bag'
    clock = FakeClock()
    writer = BagWriter(bag, 'mcap', clock=clock).open()
    writer.add_topic('/big', 'std_msgs/msg/String', STREAM)
    payload = 'x' * 100_000
    for i in range(15):
        clock.now = 0.0 if i < 10 else 1.0 if i == 10 else 1.5
        writer.write('/big', 1_000 + i, string(f'{i:04d}{payload}'))
    # the 11th message, a second after the first, flushed all 11; four came after
    assert writer.open_messages == 4
    os.close(writer._journal_fd)
    report = repair(bag)
    texts = [m.data[:4] for _, _, _, m in read_messages(bag)]
    assert texts == [f'{i:04d}' for i in range(11)]
    assert report.salvaged == 11 == foxglove_read(bag)
    writer._split.file.abort()


def test_the_flush_is_due_a_second_after_the_receipt_not_the_write(tmp_path):
    # a recorder 0.7 s behind its readers: a message received at 0 is written at 0.7; its
    # chunk is due at 1.0 (its receipt plus a second), not at 1.7 (its write plus a
    # second), so a kill loses at most about a second of what reached the recorder
    from crawler_ros.bag.writer import MIN_FLUSH_INTERVAL
    clock = FakeClock()
    writer = BagWriter(tmp_path / 'bag', 'mcap', clock=clock).open()
    writer.add_topic('/crawler/setpoints', 'sensor_msgs/msg/JointState', STREAM)
    clock.now = 0.7
    writer.write('/crawler/setpoints', 1_000, joint_state(0), received=0.0)
    clock.now = 0.99
    assert not writer.tick() and writer.open_messages == 1
    clock.now = 1.0
    assert writer.tick() and writer.open_messages == 0
    # a backlog of more than a second flushes at once, but a chunk per message it is not
    writer.write('/crawler/setpoints', 2_000, joint_state(1), received=-0.5)
    assert writer.open_messages == 1  # within MIN_FLUSH_INTERVAL of the last flush
    clock.now = 1.0 + MIN_FLUSH_INTERVAL
    assert writer.tick() and writer.open_messages == 0
    writer._split.file.abort()


def test_a_sqlite3_backlog_closes_a_file_a_second_not_one_per_flush_check(tmp_path):
    # a recorder 5 s behind: every message was received long ago, but a sqlite3 flush
    # closes the file, so files close flush_seconds apart at most (10 writes a second
    # for 3 s: 3 files, not 30)
    clock = FakeClock()
    writer = BagWriter(tmp_path / 'bag', 'sqlite3', clock=clock).open()
    writer.add_topic('/crawler/setpoints', 'sensor_msgs/msg/JointState', STREAM)
    for k in range(30):
        clock.now = 10.0 + 0.1 * k
        writer.write('/crawler/setpoints', k * 1_000, joint_state(k), received=clock.now - 5.0)
    assert len(writer.splits) == 3, writer.splits
    writer.close()


@pytest.mark.parametrize('storage', STORAGES)
def test_a_truncated_file_is_one_clear_error_and_repair_keeps_what_it_can(tmp_path, storage):
    # MCAP: files of a second of stamps, chunks of a quarter of a second; sqlite3: a file
    # a second of the clock
    bag = tmp_path / 'bag'
    options = {'mcap': {'max_bag_duration': 1, 'flush_seconds': 0.25}, 'sqlite3': {}}
    record(bag, storage, seconds=3, **options[storage])
    victim = bag / f'bag_1{SUFFIX[storage]}'
    with Reader(victim) as reader:
        in_victim = [STORE.deserialize_cdr(raw, c.msgtype).header.stamp.sec
                     for c, _, raw in reader.messages()]
    victim.write_bytes(victim.read_bytes()[:victim.stat().st_size // 2])
    with pytest.raises(BagError) as error:
        list(read_raw(bag))
    assert '\n' not in str(error.value) and 'bag' in str(error.value)
    report = repair(bag)
    seqs = [m.header.stamp.sec for _, _, _, m in read_messages(bag, ['/crawler/setpoints'])]
    others = sorted(set(range(60)) - set(in_victim))
    # MCAP: stamps 2.05 .. 3.05 s (rosbag2's rule: a file spans at most its duration);
    # sqlite3: a second of the clock, a sample more or less with its rounding
    assert len(in_victim) == 21 if storage == 'mcap' else 20 <= len(in_victim) <= 22
    if storage == 'sqlite3':
        # no part of a sqlite3 file can be trusted: it is left out
        assert [d.split(' ')[0] for d in report.dropped] == [victim.name]
        assert sorted(seqs) == others
        return
    # MCAP: the complete chunks of its first half are kept, the torn one is not
    assert report.recovered == [victim.name] and not report.dropped
    kept = sorted(set(seqs) - set(others))
    assert sorted(seqs) == sorted(others + kept)
    assert kept == in_victim[:len(kept)] and 5 <= len(kept) < 21, kept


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
    with pytest.raises(BagError, match='max_bag_size must be >= 0'):
        BagWriter(tmp_path / 'x', max_bag_size=-1)
    with pytest.raises(BagError, match='max_bag_duration must be >= 0'):
        BagWriter(tmp_path / 'x', max_bag_duration=-1.0)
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
    # the open file was consistent after all: closed in place, repair kept it
    assert seqs == list(range(60))
