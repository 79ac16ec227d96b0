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

"""The patched CDR templates against rclpy's and rosbags' own (de)serialisation."""

from crawler_ros.nodes import cdr
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.typesys import get_typestore, Stores
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


@pytest.mark.parametrize('segments', [1, 2, 3, 7, 200])
def test_joint_state_template_is_the_message(segments):
    rng = np.random.default_rng(segments)
    template = cdr.joint_state_template(segments)
    for _ in range(3):
        stamp = int(rng.integers(0, 2 ** 31)) * 10 ** 9 + int(rng.integers(10 ** 9))  # int32 sec
        position, velocity = rng.random(segments) + 0.1, rng.normal(size=segments)
        template.set_stamp(stamp)
        template.set_array('position', position)
        template.set_array('velocity', velocity)
        msg = deserialize_message(template.data(), JointState)
        assert msg.header.stamp.sec * 10 ** 9 + msg.header.stamp.nanosec == stamp
        assert msg.name == [f'segment_{i}' for i in range(segments)]
        assert list(msg.position) == position.tolist()
        assert list(msg.velocity) == velocity.tolist()
        assert list(msg.effort) == []
        # what the recorder writes must read back through rosbags (`crawler bag`)
        other = TYPESTORE.deserialize_cdr(template.data(), 'sensor_msgs/msg/JointState')
        assert other.position.tolist() == position.tolist()


def test_a_wrong_length_cannot_spill_into_the_next_field():
    template = cdr.joint_state_template(3)
    with pytest.raises(ValueError):
        template.set_array('position', np.ones(4))


def test_odometry_template_and_reader():
    template = cdr.odometry_template()
    template.set_stamp(12_345_678_901)
    template.set_double('x', -0.125)
    template.set_double('velocity', 3.5)
    msg = deserialize_message(template.data(), Odometry)
    expected = Odometry()
    expected.header.frame_id, expected.child_frame_id = 'odom', 'base_link'
    expected.header.stamp.sec, expected.header.stamp.nanosec = 12, 345_678_901
    expected.pose.pose.orientation.w = 1.0
    expected.pose.pose.position.x, expected.twist.twist.linear.x = -0.125, 3.5
    assert msg == expected
    assert cdr.odometry_stamp_x(template.data()) == (12_345_678_901, -0.125)
    TYPESTORE.deserialize_cdr(template.data(), 'nav_msgs/msg/Odometry')


@pytest.mark.parametrize('frame', ['', 'a', 'ab', 'abc', 'odom', 'world_frame_7'])
@pytest.mark.parametrize('child', ['', 'b', 'base_link', 'xyzzy12'])
def test_odometry_reader_takes_any_frame_ids(frame, child):
    msg = Odometry()
    msg.header.frame_id, msg.child_frame_id = frame, child
    msg.header.stamp.sec, msg.header.stamp.nanosec = 7, 8
    msg.pose.pose.position.x, msg.pose.pose.position.y = 0.75, 9.0
    assert cdr.odometry_stamp_x(serialize_message(msg)) == (7_000_000_008, 0.75)


def test_clock_bytes():
    data = cdr.ClockBytes().data(4_000_000_123)
    msg = deserialize_message(data, Clock)
    assert (msg.clock.sec, msg.clock.nanosec) == (4, 123)
