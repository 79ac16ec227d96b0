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

"""Bag completeness: the gait's schedule against the stamps recorded, offline (no rclpy)."""

import io
import json

from crawler_ros.bag import BagWriter
from crawler_ros.bag import completeness as comp
from crawler_ros.bag.info import bag_info, format_info
from crawler_ros.core import params as schema
from crawler_ros.core.schedule import Schedule
import numpy as np
import pytest
from rosbags.typesys import get_typestore, Stores

STORE = get_typestore(Stores.ROS2_JAZZY)
TYPES = {'/crawler/setpoints': 'sensor_msgs/msg/JointState',
         '/crawler/joint_states': 'sensor_msgs/msg/JointState',
         '/crawler/odom': 'nav_msgs/msg/Odometry', '/crawler/gait': 'std_msgs/msg/String'}


def gait(start_ns=0, cycles=3, rate=200.0, first_cycle=0, run='r1', **params):
    """Return a gait description as the generator publishes it, and its schedule."""
    stroke = schema.build_stroke(schema.resolve({'gait.rate': rate, **params}))
    schedule = Schedule.of(stroke, rate)
    return {'start_ns': start_ns, 'cycles': cycles, 'first_cycle': first_cycle, 'run': run,
            'schedule': schedule.describe()}, schedule


def stamps_of(description, schedule, count=None):
    count = count or (description['cycles'] - description['first_cycle']) * schedule.samples + 1
    return [schedule.stamp_ns(k, description['start_ns']) for k in range(count)]


def serialize(topic: str, stamp: int) -> bytes:
    types = STORE.types
    header = types['std_msgs/msg/Header'](
        stamp=types['builtin_interfaces/msg/Time'](sec=stamp // 10**9, nanosec=stamp % 10**9),
        frame_id='')
    if topic.endswith('odom'):
        msg = types['nav_msgs/msg/Odometry'](
            header=header, child_frame_id='',
            pose=types['geometry_msgs/msg/PoseWithCovariance'](
                pose=types['geometry_msgs/msg/Pose'](
                    position=types['geometry_msgs/msg/Point'](x=0.0, y=0.0, z=0.0),
                    orientation=types['geometry_msgs/msg/Quaternion'](
                        x=0.0, y=0.0, z=0.0, w=1.0)),
                covariance=np.zeros(36)),
            twist=types['geometry_msgs/msg/TwistWithCovariance'](
                twist=types['geometry_msgs/msg/Twist'](
                    linear=types['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0),
                    angular=types['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0)),
                covariance=np.zeros(36)))
    else:
        msg = types['sensor_msgs/msg/JointState'](
            header=header, name=['segment_0'], position=np.array([1.0]),
            velocity=np.array([0.0]), effort=np.array([], dtype=np.float64))
    return bytes(STORE.serialize_cdr(msg, TYPES[topic]))


def write_bag(path, descriptions, streams):
    """Write a bag with the gait descriptions and each stream's stamps (topic -> stamps)."""
    with BagWriter(path, 'mcap') as writer:
        for topic, msgtype in TYPES.items():
            writer.add_topic(topic, msgtype)
        t = 1
        for description in descriptions:
            data = STORE.serialize_cdr(STORE.types['std_msgs/msg/String'](
                data=json.dumps(description)), 'std_msgs/msg/String')
            writer.write('/crawler/gait', t, bytes(data))
            t += 1
        for topic, stamps in streams.items():
            for stamp in stamps:
                writer.write(topic, t, serialize(topic, stamp))
                t += 1
    return path


def test_complete_bag_is_complete(tmp_path):
    description, schedule = gait()
    stamps = stamps_of(description, schedule)
    bag = write_bag(tmp_path / 'b', [description], {t: stamps for t in comp.STAMPED_TOPICS})
    result = comp.check(bag, through_end=True)
    assert result.complete and result.missing == 0 and result.lines() == []
    assert all(t.received == 3 * schedule.samples + 1 for t in result.streams.values())
    info = bag_info(bag)
    assert info['complete'] is True
    assert 'complete:   yes' in format_info(info)


def test_removed_messages_are_found_with_the_first_gap(tmp_path):
    description, schedule = gait()
    stamps = stamps_of(description, schedule)
    short = stamps[:100] + stamps[130:400] + stamps[405:]  # 30 + 5 missing
    bag = write_bag(tmp_path / 'b', [description],
                    {'/crawler/setpoints': short, '/crawler/joint_states': stamps,
                     '/crawler/odom': stamps})
    result = comp.check(bag)
    assert not result.complete
    track = result.streams['/crawler/setpoints']
    assert track.missing == 35 and track.received == len(stamps) - 35
    gap = track.first_gap
    assert (gap.count, gap.first_ns, gap.last_ns) == (30, stamps[100], stamps[129])
    lines = result.lines()
    assert len(lines) == 1 and lines[0].startswith('/crawler/setpoints: ')
    assert '35 missing' in lines[0] and str(stamps[100]) in lines[0]
    out = io.StringIO()
    assert comp.check_run(bag, True, out) is False
    assert out.getvalue().count('\n') == 1 and 'bag incomplete' in out.getvalue()
    info = bag_info(bag)
    assert info['complete'] is False and info['missing'] == 35
    assert 'complete:   no, 35 scheduled samples missing' in format_info(info)


def test_a_lost_tail_and_head(tmp_path):
    description, schedule = gait()
    stamps = stamps_of(description, schedule)
    bag = write_bag(tmp_path / 'b', [description],
                    {'/crawler/setpoints': stamps[7:], '/crawler/joint_states': stamps,
                     '/crawler/odom': stamps[:-12]})
    # a stream short of the others is short even when the run did not finish
    result = comp.check(bag, through_end=False)
    assert result.streams['/crawler/setpoints'].missing == 7
    assert result.streams['/crawler/setpoints'].first_gap.first_ns == 0
    assert result.streams['/crawler/odom'].missing == 12
    assert result.streams['/crawler/odom'].first_gap.last_ns == stamps[-1]
    assert result.streams['/crawler/joint_states'].missing == 0


def test_every_stream_short_of_the_gait_end(tmp_path):
    description, schedule = gait()
    stamps = stamps_of(description, schedule)[:-50]
    bag = write_bag(tmp_path / 'b', [description], {t: stamps for t in comp.STAMPED_TOPICS})
    assert comp.check(bag, through_end=False).complete  # a run stopped early: as far as it got
    finished = comp.check(bag, through_end=True)  # `crawler run` saw every cycle: must reach it
    assert finished.missing == 3 * 50


def test_stroke_change_and_real_time_start(tmp_path):
    """Two epochs (a change at a cycle boundary), a real-time start stamp."""
    start = 1_700_000_000_123_456_789
    first, schedule = gait(start_ns=start, cycles=4, rate=200.0)
    boundary = start + 2 * schedule.period_ns
    second, other = gait(start_ns=boundary, cycles=4, first_cycle=2, rate=100.0,
                         **{'gait.type': 'square_wave'})
    stamps = [schedule.stamp_ns(k, start) for k in range(2 * schedule.samples)]
    stamps += [other.stamp_ns(k, boundary) for k in range(2 * other.samples + 1)]
    streams = {t: stamps for t in comp.STAMPED_TOPICS}
    assert comp.check(write_bag(tmp_path / 'a', [first, second], streams), True).complete
    streams['/crawler/odom'] = stamps[:2 * schedule.samples - 3] + stamps[2 * schedule.samples:]
    result = comp.check(write_bag(tmp_path / 'b', [first, second], streams), True)
    assert result.streams['/crawler/odom'].missing == 3


def test_a_restarted_generator_is_not_a_gap(tmp_path):
    """A killed run ends where its streams end; the new run starts on its own schedule."""
    first, schedule = gait(cycles=10, run='a')
    killed = stamps_of(first, schedule, 250)
    restart = 2 * schedule.period_ns
    second, _ = gait(start_ns=restart, cycles=10, first_cycle=0, run='b')
    resumed = [schedule.stamp_ns(k, restart) for k in range(3 * schedule.samples + 1)]
    bag = write_bag(tmp_path / 'b', [first, second],
                    {t: killed + resumed for t in comp.STAMPED_TOPICS})
    result = comp.check(bag)
    assert result.complete, result.lines()


def test_no_gait_is_not_complete(tmp_path):
    bag = write_bag(tmp_path / 'b', [], {'/crawler/setpoints': [0, 5_000_000]})
    result = comp.check(bag)
    # unknown, not complete: without a schedule no stamp is known to be due
    assert result.complete is None and result.complete_text() == 'unknown'
    assert 'no /crawler/gait' in result.lines()[0]
    info = bag_info(bag)
    assert info['complete'] is None and info['missing'] is None
    assert 'complete:   unknown (no /crawler/gait' in format_info(info)


def test_stamps_off_the_schedule_and_repeats():
    description, schedule = gait()
    timeline = comp.Timeline()
    track = comp.StreamTrack('setpoints', timeline)
    track.feed(0)  # before the gait: held, then placed
    assert timeline.add_gait_json(json.dumps(description))
    for stamp in (schedule.stamp_ns(1), schedule.stamp_ns(1), schedule.stamp_ns(1) + 123,
                  schedule.stamp_ns(3)):
        track.feed(stamp)
    assert (track.received, track.repeated, track.unexpected, track.missing) == (3, 1, 1, 1)


BAD_GAITS = [{}, {'start_ns': 0, 'schedule': {'period_ns': 0, 'offsets_ns': [0]}},
             {'start_ns': 'x', 'schedule': {}}]


@pytest.mark.parametrize('bad', BAD_GAITS)
def test_bad_gait_descriptions_are_ignored(bad):
    timeline = comp.Timeline()
    assert not timeline.add_gait_json(json.dumps(bad)) and not timeline
    assert not timeline.add_gait_json('not json')
