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
CDR bytes for the high-rate messages, without building a Python message each time.

rclpy converts a message field by field (an Odometry carries two 36-double covariances),
which costs more than integrating the interval it reports. A template is serialised once
by rclpy and then patched in place: the fields' offsets are found by serialising marker
values, so the layout is rclpy's own. `odometry_stamp_x` reads the two fields a reader of
/crawler/odom needs from the bytes, for any frame ids.
"""

import struct
from typing import Any, Callable, Dict, Tuple

import numpy as np
from rclpy.serialization import serialize_message

_MARK_SEC, _MARK_NANOSEC = 0x5A17C0DE, 0x1D00DAD
_MARKS = (1.0e300 * 1.2345, 1.0e300 * 2.3456, 1.0e300 * 3.4567)
_LITTLE = 1  # encapsulation kind: 0x0001 is CDR little endian, 0x0000 big endian
# A field's setter on the message (sets one float64) and how many float64 it spans
Fields = Dict[str, Tuple[Callable[[Any, float], None], int]]


def _offset(data: bytes, value: bytes) -> int:
    found = data.find(value)
    if found < 0 or data.find(value, found + 1) >= 0:
        raise ValueError('marker not found exactly once in the serialised template')
    return found


class Template:
    """A serialised message whose header stamp and chosen float64 fields are patched."""

    def __init__(self, message: Any, fields: Fields):
        """
        Serialise `message` with markers in `fields` and find where they land.

        `fields` maps a name to (setter, count): setter(message, value) sets one float64,
        or the first of `count` contiguous ones (a float64 array of that length).
        """
        message.header.stamp.sec, message.header.stamp.nanosec = _MARK_SEC, _MARK_NANOSEC
        for mark, (setter, _) in zip(_MARKS, fields.values()):
            setter(message, mark)
        self.buffer = bytearray(serialize_message(message))
        order = '<' if self.buffer[1] == _LITTLE else '>'
        self._stamp = struct.Struct(order + 'iI')
        self._stamp_at = _offset(self.buffer, self._stamp.pack(_MARK_SEC, _MARK_NANOSEC))
        self._double = struct.Struct(order + 'd')
        self._dtype = np.dtype(order + 'f8')
        self.offsets = {name: _offset(self.buffer, self._double.pack(mark))
                        for name, mark in zip(fields, _MARKS)}
        self.counts = {name: count for name, (_, count) in fields.items()}
        self.set_stamp(0)
        for name in fields:
            self.set_double(name, 0.0)

    def trim(self, size: int) -> None:
        """
        Cut the buffer to the message's CDR size.

        rmw_serialize pads a JointState with an empty last array to 8 bytes; rosbags (and
        with it `crawler bag`) refuses a message longer than its fields.
        """
        del self.buffer[size:]

    def set_stamp(self, stamp_ns: int) -> None:
        """Patch the header stamp [ns] in."""
        sec, nanosec = divmod(stamp_ns, 1_000_000_000)
        self._stamp.pack_into(self.buffer, self._stamp_at, sec, nanosec)

    def set_double(self, name: str, value: float) -> None:
        """Patch the float64 field `name` in."""
        self._double.pack_into(self.buffer, self.offsets[name], value)

    def set_array(self, name: str, values: np.ndarray) -> None:
        """Patch the float64 array field `name` in (its length is fixed)."""
        view = np.frombuffer(self.buffer, self._dtype, self.counts[name], self.offsets[name])
        view[:] = values  # a wrong length raises, it cannot spill into the next field

    def data(self) -> bytes:
        """Return the serialised message as it stands."""
        return bytes(self.buffer)


def odometry_template(frame_id: str = 'odom', child_frame_id: str = 'base_link') -> Template:
    """Return an Odometry (frame_id, child_frame_id): stamp, x and linear velocity patched."""
    from nav_msgs.msg import Odometry
    odom = Odometry()
    odom.header.frame_id, odom.child_frame_id = frame_id, child_frame_id
    odom.pose.pose.orientation.w = 1.0

    def set_x(msg: Odometry, value: float) -> None:
        """Set pose.pose.position.x [m]."""
        msg.pose.pose.position.x = value

    def set_velocity(msg: Odometry, value: float) -> None:
        """Set twist.twist.linear.x [m/s]."""
        msg.twist.twist.linear.x = value
    return Template(odom, {'x': (set_x, 1), 'velocity': (set_velocity, 1)})


def joint_state_template(segments: int) -> Template:
    """Return a JointState of segment_0..: stamp, position and velocity arrays patched."""
    from sensor_msgs.msg import JointState
    joints = JointState(name=[f'segment_{i}' for i in range(segments)],
                        position=[0.0] * segments, velocity=[0.0] * segments)

    def set_position(msg: JointState, value: float) -> None:
        """Set the first position [m]."""
        msg.position[0] = value

    def set_velocity(msg: JointState, value: float) -> None:
        """Set the first velocity [m/s]."""
        msg.velocity[0] = value
    template = Template(joints, {'position': (set_position, segments),
                                 'velocity': (set_velocity, segments)})
    template.trim(template.offsets['velocity'] + 8 * segments + 4)  # + the empty effort
    return template


class ClockBytes:
    """A rosgraph_msgs/Clock: one builtin_interfaces/Time after the encapsulation."""

    def __init__(self):
        from rosgraph_msgs.msg import Clock
        self.buffer = bytearray(serialize_message(Clock()))
        self._stamp = struct.Struct(('<' if self.buffer[1] == _LITTLE else '>') + 'iI')

    def data(self, stamp_ns: int) -> bytes:
        """Return the serialised Clock at `stamp_ns` [ns]."""
        self._stamp.pack_into(self.buffer, 4, *divmod(stamp_ns, 1_000_000_000))
        return bytes(self.buffer)


def _align(offset: int, size: int) -> int:
    # CDR aligns relative to the payload, which starts after the 4-byte encapsulation
    return 4 + -(-(offset - 4) // size) * size


def odometry_stamp_x(data: bytes) -> Tuple[int, float]:
    """Return (stamp in ns, pose.pose.position.x [m]) of a CDR nav_msgs/Odometry."""
    order = '<' if data[1] == _LITTLE else '>'
    sec, nanosec, frame_length = struct.unpack_from(order + 'iII', data, 4)
    offset = _align(16 + frame_length, 4)
    (child_length,) = struct.unpack_from(order + 'I', data, offset)
    offset = _align(offset + 4 + child_length, 8)
    (x,) = struct.unpack_from(order + 'd', data, offset)
    return sec * 1_000_000_000 + nanosec, x
