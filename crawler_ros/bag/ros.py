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

"""The ROS side of bags (rclpy): message classes, and QoS between rclpy and rosbags."""

import importlib
from typing import Sequence

from crawler_ros.bag.errors import BagError
from rclpy.duration import Duration
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                       ReliabilityPolicy)
from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness, QosReliability,
                                QosTime)


def message_class(msgtype: str) -> type:
    """Return the Python class of a message type such as 'std_msgs/msg/String'."""
    parts = msgtype.split('/')
    if len(parts) != 3:
        raise BagError(f'invalid message type name {msgtype!r}')
    package, kind, name = parts
    try:
        return getattr(importlib.import_module(f'{package}.{kind}'), name)
    except (ImportError, AttributeError):
        raise BagError(f'message type {msgtype} is not installed (no Python module '
                       f'{package}.{kind} with {name})') from None


def _time(duration: Duration) -> QosTime:
    return QosTime(*divmod(duration.nanoseconds, 1_000_000_000))


def qos_to_rosbags(profile: QoSProfile) -> Qos:
    """Convert an rclpy QoS profile (e.g. what a publisher offers) to rosbags' Qos."""
    return Qos(
        QosHistory[profile.history.name], profile.depth,
        QosReliability[profile.reliability.name], QosDurability[profile.durability.name],
        _time(profile.deadline), _time(profile.lifespan),
        QosLiveliness[profile.liveliness.name], _time(profile.liveliness_lease_duration),
        bool(profile.avoid_ros_namespace_conventions))


def playback_qos(offered: Sequence[Qos]) -> QoSProfile:
    """
    Choose the QoS to publish a recorded topic with, from what its publishers offered.

    Reliable if every recorded publisher was reliable, transient local if every one was
    (rosbag2 play adapts the same way); keep-last and deep, since what was offered as
    history is not known (DDS does not propagate it).
    """
    reliable = not offered or all(q.reliability == QosReliability.RELIABLE for q in offered)
    latched = bool(offered) and all(q.durability == QosDurability.TRANSIENT_LOCAL
                                    for q in offered)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=1000 if reliable else 100,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
        liveliness=LivelinessPolicy.AUTOMATIC)
