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

"""The simulator's odom -> base_link on /tf (REP 105), where tf2_msgs is importable."""

from crawler_ros.core import frames
from rclpy.qos import QoSProfile, ReliabilityPolicy

# tf2_ros's TransformBroadcaster: reliable, volatile, depth 100
TF_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
# RViz and tf2 listeners interpolate: 50 Hz of stamp time is plenty, not every setpoint
TF_PERIOD_NS = 20_000_000


class OdomTf:
    """Publishes odom -> base_link at x1, at most every TF_PERIOD_NS of stamp time."""

    def __init__(self, node, odom_frame: str, base_frame: str):
        self.odom_frame, self.base_frame = odom_frame, base_frame
        self.last_ns = None
        try:
            from geometry_msgs.msg import TransformStamped
            from tf2_msgs.msg import TFMessage
        except ImportError as error:
            # said once; odometry, markers and the rest go on without /tf
            node.get_logger().warn(f'not publishing /tf: tf2_msgs is not importable ({error})')
            self.publisher = None
            return
        self._message, self._transform = TFMessage, TransformStamped
        self.publisher = node.create_publisher(TFMessage, '/tf', TF_QOS)

    def publish(self, x1: float, stamp_ns: int) -> None:
        """Publish the transform for x1 at stamp_ns unless one went out just before."""
        if self.publisher is None:
            return
        if self.last_ns is not None and 0 <= stamp_ns - self.last_ns < TF_PERIOD_NS:
            return
        self.last_ns = stamp_ns
        tf = frames.odom_to_base(x1, stamp_ns, self.odom_frame, self.base_frame)
        msg = self._transform()
        msg.header.stamp.sec, msg.header.stamp.nanosec = tf.sec, tf.nanosec
        msg.header.frame_id, msg.child_frame_id = tf.frame_id, tf.child_frame_id
        t, r = msg.transform.translation, msg.transform.rotation
        t.x, t.y, t.z = tf.translation
        r.x, r.y, r.z, r.w = tf.rotation
        self.publisher.publish(self._message(transforms=[msg]))
