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

"""The QoS profiles of the crawler's data topics (docs/interfaces.md, "Topics")."""

from rclpy.qos import (DurabilityPolicy, HistoryPolicy, qos_profile_sensor_data, QoSProfile,
                       ReliabilityPolicy)

# Setpoints must never be lost: reliable, deep enough to ride out a stalled reader, and
# transient local so a reader matched a moment late (the recorder) still gets them all.
SETPOINT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10000,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
# What a reader takes from a stream it must not replay after a restart (the simulator).
LIVE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10000,
                      reliability=ReliabilityPolicy.RELIABLE)
# Descriptions (the gait, the parameters in force) are latched for late joiners.
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
# Odometry feeds the estimator's cycle accounting: like the setpoints, so a late or
# restarted estimator resynchronises from the history.
STATE_QOS = SETPOINT_QOS
# /clock as rclpy's time source subscribes to it (reliable, volatile); deep on the writer's
# side so a recorder that lags a fast-mode window behind still gets every tick.
CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10000,
                       reliability=ReliabilityPolicy.RELIABLE)
# Progress is one message per cycle and must reach late readers such as `crawler run`.
PROGRESS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
# A best-effort reader (sensor data QoS, volatile) matches reliable and best-effort
# writers alike; the estimator adds one when a best-effort odometry publisher appears
# (rclpy 7.1.6 has BEST_AVAILABLE too, but it is fixed when the reader is created).
SENSOR_QOS = QoSProfile(history=qos_profile_sensor_data.history, depth=1000,
                        reliability=ReliabilityPolicy.BEST_EFFORT,
                        durability=qos_profile_sensor_data.durability)
