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

"""The readers of a stream's history: transient local, and volatile once a source needs it."""

from typing import Any, Callable, Optional

from crawler_ros.nodes.drain import drain
from crawler_ros.nodes.qos import LIVE_QOS, SETPOINT_QOS
from crawler_ros.nodes.timers import steady_timer
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile


class HistoryReader:
    """
    A transient-local reader of a stream, and a volatile one once a source needs it.

    Transient local gets what a publisher of ours sent before the match; a source that
    offers only volatile durability (`ros2 topic pub`, a robot's driver) would not match
    it, so a volatile reader is added as soon as one appears. A message may then arrive
    twice: the callers ignore exact repeats. `raw`: the callback gets the CDR bytes.
    `quiet`: no rclpy warning when an incompatible (best-effort) source appears.
    `matched`: how many publishers each reader is matched to (its matched events).
    """

    def __init__(self, node: Node, msg_type: type, topic: str, callback: Callable[[Any], None],
                 qos: Optional[QoSProfile] = None, raw: bool = False, quiet: bool = False):
        """Read `topic` from its history on, into `callback`."""
        self.node, self.msg_type, self.callback, self.raw = node, msg_type, callback, raw
        self.quiet = quiet
        self.matched = []
        self.readers = []
        self._subscribe(topic, qos or SETPOINT_QOS)
        self.timer = steady_timer(node, 0.2, self._check)

    def _subscribe(self, topic: str, qos):
        index = len(self.readers)
        self.matched.append(0)
        events = SubscriptionEventCallbacks(
            matched=lambda event: self._on_matched(index, event),
            incompatible_qos=(lambda event: None) if self.quiet else None)
        self.readers.append(self.node.create_subscription(
            self.msg_type, topic, lambda msg: self._on_message(index, msg), qos,
            raw=self.raw, event_callbacks=events))

    def _on_matched(self, index: int, event):
        self.matched[index] = event.current_count

    def _on_message(self, index: int, msg):
        self.callback(msg)
        drain(self.readers[index], lambda taken, info: self.callback(taken))

    def _check(self):
        offers = self.node.get_publishers_info_by_topic(self.readers[0].topic_name)
        if any(o.qos_profile.durability == DurabilityPolicy.VOLATILE for o in offers):
            self._subscribe(self.readers[0].topic_name, LIVE_QOS)
            self.node.destroy_timer(self.timer)
