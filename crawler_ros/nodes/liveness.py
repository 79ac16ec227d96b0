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
Liveness (docs/interfaces.md): heartbeats, and the peers watched by their QoS events.

Every node offers `~/_alive`, a data-free heartbeat whose writer has an AUTOMATIC
liveliness lease and a deadline; a peer's reader requests the same, so DDS itself reports
a process that vanished or stopped (SIGSTOP: the lease) and a node whose executor is stuck
(the deadline), in about LEASE seconds, not the ~20 s participant lease the graph goes by.
The data topics keep their QoS: a source without a lease (`ros2 topic pub`, a robot's
driver) still matches them.
"""

import functools
import math
import time
from typing import Iterable

from crawler_ros.nodes.timers import steady_timer
from rclpy.duration import Duration
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                       ReliabilityPolicy)
from rclpy.timer import Timer
from std_msgs.msg import Empty

LEASE = 2.0  # [s]
HEARTBEAT = 0.5  # [s] between heartbeats, well inside the deadline
ALIVE_TOPIC = '~/_alive'
ALIVE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                       reliability=ReliabilityPolicy.BEST_EFFORT,
                       durability=DurabilityPolicy.VOLATILE,
                       liveliness=LivelinessPolicy.AUTOMATIC,
                       liveliness_lease_duration=Duration(seconds=LEASE),
                       deadline=Duration(seconds=LEASE))


def heartbeat(node: Node) -> Timer:
    """
    Offer the node's `~/_alive`: a liveliness lease and a deadline its peers watch.

    Args:
        node: the node.

    Returns:
        The timer that publishes it every HEARTBEAT seconds (steady clock).
    """
    publisher = node.create_publisher(Empty, ALIVE_TOPIC, ALIVE_QOS)
    timer = steady_timer(node, HEARTBEAT, lambda: publisher.publish(Empty()))
    node.heartbeat_writer = (timer, publisher)
    return timer


def withdraw_heartbeat(node: Node) -> None:
    """
    Destroy the node's heartbeat writer: a stopping node tells its peers it goes.

    Its liveliness would outlast its heartbeats by its wind-down (up to 8 s waiting for
    acknowledgements): a recorder that hears nothing from live peers is deaf, so its
    peers must not stay live while they stop (nodes/hearing.py).

    Args:
        node: the node (nothing happens if it has no heartbeat).
    """
    writer = getattr(node, 'heartbeat_writer', None)
    if writer is not None:
        timer, publisher = writer
        node.destroy_timer(timer)  # a wind-down that spins must not publish on it
        node.destroy_publisher(publisher)
        node.heartbeat_writer = None


class PeerWatch:
    """
    The crawler's peer nodes in our namespace, by their heartbeats' QoS events.

    A peer is gone once its liveliness was lost (killed, stopped) or its writer unmatched,
    or once its writer matched and asserted no liveliness within a lease: a peer killed
    soon after we started (its first assertion can come a second or more after the match,
    more after a restart) was never alive to us, and would otherwise never be reported.
    It is silent while its heartbeat misses the deadline (alive, but its executor stuck);
    a restarted peer is alive again at its first liveliness assertion. Silent needs a peer
    in another participant (process): within one, Fast DDS asserts no automatic liveliness
    to local readers, so a local writer that stops writing is gone at its deadline.
    """

    def __init__(self, node: Node, peers: Iterable[str]):
        """Watch the heartbeats of `peers` (node names) in `node`'s namespace."""
        self.node, self.peers = node, tuple(peers)
        namespace = node.get_namespace().rstrip('/')
        self.names = {peer: f'{namespace}/{peer}' for peer in self.peers}
        self.alive = dict.fromkeys(self.peers, 0)   # writers alive now
        self.seen = set()                            # asserted liveliness once
        self.matched_at = {}                         # peer -> monotonic time of its match
        self.missed_at = {}                          # peer -> monotonic time of a miss
        self.readers = [node.create_subscription(
            Empty, f'{self.names[peer]}/_alive', lambda msg: None, ALIVE_QOS,
            event_callbacks=SubscriptionEventCallbacks(
                liveliness=functools.partial(self._on_liveliness, peer),
                deadline=functools.partial(self._on_deadline, peer),
                matched=functools.partial(self._on_matched, peer)))
            for peer in self.peers]

    def _on_liveliness(self, peer, event):
        self.alive[peer] = event.alive_count
        if event.alive_count:
            self.seen.add(peer)
            self.missed_at.pop(peer, None)

    def _on_deadline(self, peer, event):
        self.missed_at[peer] = time.monotonic()

    def _on_matched(self, peer, event):
        if event.current_count == 0:
            self.alive[peer] = 0
        elif event.current_count_change > 0:
            self.matched_at[peer] = time.monotonic()

    def gone(self) -> list:
        """Return the peers known (seen, or matched a lease ago) and not alive now, by name."""
        known_since = time.monotonic() - LEASE
        return [self.names[p] for p in self.peers if not self.alive[p]
                and (p in self.seen or self.matched_at.get(p, math.inf) < known_since)]

    def silent(self) -> list:
        """Return the peers alive whose heartbeat missed its deadline within a lease."""
        now = time.monotonic()
        return [self.names[p] for p in self.peers if self.alive[p]
                and now - self.missed_at.get(p, -math.inf) < LEASE]
