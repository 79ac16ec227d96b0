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

"""Messages the tests write into bags (rosbags' types) and read back out of them."""

from typing import Iterable, Tuple

from crawler_ros.core.schedule import NS
import numpy as np
from rosbags.typesys import get_typestore, Stores

STORE = get_typestore(Stores.ROS2_JAZZY)
T = STORE.types


def serialize(msg: object) -> bytes:
    """Return the CDR bytes of a rosbags message, as a bag holds them."""
    return bytes(STORE.serialize_cdr(msg, msg.__msgtype__))


def header(ns: int) -> object:
    """Return a std_msgs/Header stamped `ns` [ns since the epoch] in the odom frame."""
    return T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](
        sec=ns // NS, nanosec=ns % NS), frame_id='odom')


def odometry(ns: int, x: float) -> object:
    """Return a nav_msgs/Odometry stamped `ns` [ns] at rest at x [m], unit orientation."""
    pose = T['geometry_msgs/msg/PoseWithCovariance'](
        pose=T['geometry_msgs/msg/Pose'](
            position=T['geometry_msgs/msg/Point'](x=x, y=0.0, z=0.0),
            orientation=T['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.0, w=1.0)),
        covariance=np.zeros(36))
    twist = T['geometry_msgs/msg/TwistWithCovariance'](
        twist=T['geometry_msgs/msg/Twist'](
            linear=T['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0),
            angular=T['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0)),
        covariance=np.zeros(36))
    return T['nav_msgs/msg/Odometry'](header=header(ns), child_frame_id='base_link',
                                      pose=pose, twist=twist)


def setpoint_path(setpoints: Iterable[object]) -> Tuple[np.ndarray, np.ndarray]:
    """
    Return the stamps and the lengths of JointState setpoints, in their order.

    Args:
        setpoints: sensor_msgs/JointState messages (rclpy's or a bag reader's).

    Returns:
        (stamps [ns], one row of segment lengths [m] a setpoint).
    """
    setpoints = list(setpoints)
    stamps = np.array([m.header.stamp.sec * NS + m.header.stamp.nanosec for m in setpoints])
    lengths = np.array([list(m.position) for m in setpoints])
    return stamps, lengths
