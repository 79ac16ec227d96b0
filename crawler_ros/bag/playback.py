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

"""Play a bag back onto the graph: raw bytes, recorded timing, recorded QoS (rclpy)."""

from pathlib import Path
import time
from typing import Callable, List, Optional, Sequence, Union

from crawler_ros.bag import ros as bag_ros
from crawler_ros.bag.errors import BagError
from crawler_ros.bag.reader import read_raw, summary
import rclpy
from rclpy.context import Context
from rclpy.duration import Duration
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

# /clock from the recorded stamps: at most this often, in bag time.
CLOCK_STEP_NS = 10_000_000
# Sleep in slices this long, so that a shutdown is noticed.
SLICE = 0.05
# A publisher counts a subscriber once it has discovered the reader; the reader matches the
# writer only when it discovers the writer in turn, which can come tens of ms later under load,
# and a volatile reader drops what came before. No rclpy call sees that side, so wait this long.
MATCH_SETTLE = 0.5


def play(path: Union[str, Path], *, rate: float = 1.0, topics: Optional[Sequence[str]] = None,
         loop: bool = False, wait: float = 1.0, subscribed: bool = False,
         log: Callable[[str], None] = print) -> int:
    """
    Publish the recorded messages again with their recorded timing scaled by 1/rate.

    /clock is published from the recorded stamps if the bag has no /clock of its own.

    Args:
        path: the bag.
        rate: the speed factor.
        topics: only these (default all).
        loop: again and again, until a shutdown.
        wait: seconds before the first message; with `subscribed`, at most.
        subscribed: start once every played topic has a matched subscriber (and MATCH_SETTLE
            s more, for the subscriber's side of the match).
        log: where the lines go.

    Returns:
        The number of messages published.

    Raises:
        BagError: the bag cannot be read, a topic is not in it or its type not installed.
    """
    if not rate > 0.0:
        raise BagError(f'--rate must be > 0, got {rate!r}')
    info = summary(path)
    names = [t.name for t in info.topics]
    selected = list(topics) if topics else names
    missing = [t for t in selected if t not in names]
    if missing:
        raise BagError(f'not in bag {info.path}: {", ".join(missing)} (it has '
                       f'{", ".join(names) or "no topics"})')
    chosen = [t for t in info.topics if t.name in selected]
    classes = {t.name: bag_ros.message_class(t.msgtype) for t in chosen}
    context = Context()
    rclpy.init(context=context)
    node = None
    published = 0
    try:
        node = rclpy.create_node('crawler_bag_player', context=context,
                                 start_parameter_services=False)
        publishers = {t.name: node.create_publisher(classes[t.name], t.name,
                                                    bag_ros.playback_qos(t.qos))
                      for t in chosen}
        clock_pub = None
        if info.topic('/clock') is None:
            clock_pub = node.create_publisher(Clock, '/clock', QoSProfile(depth=10))
        log(f'playing {info.path}: {info.message_count} messages, {len(chosen)} topics, '
            f'{info.duration_ns / 1e9:.3f} s at rate {rate!r}'
            + (', publishing /clock' if clock_pub else ''))
        # let subscribers match before the first message
        unmatched = _wait_for_subscribers(context, wait, dict(
            publishers, **({'/clock': clock_pub} if clock_pub else {})), subscribed)
        if unmatched:
            log(f'no subscriber after {wait:g} s on {", ".join(unmatched)}: playing anyway')
        while True:
            published += _play_once(context, path, publishers, clock_pub, rate,
                                    [t.name for t in chosen])
            if not loop or not context.ok():
                break
        deadline = time.monotonic() + 2.0
        for publisher in publishers.values():
            if publisher.qos_profile.reliability == ReliabilityPolicy.RELIABLE:
                remaining = max(0.0, deadline - time.monotonic())
                publisher.wait_for_all_acked(Duration(seconds=remaining))
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
    return published


def _wait_for_subscribers(context: Context, seconds: float, publishers: dict,
                          subscribed: bool) -> list:
    """Wait `seconds`, or until each publisher has a matched subscriber: those without."""
    def unmatched() -> List[str]:
        """Return the topics whose publisher has no matched subscriber yet."""
        return [t for t, p in publishers.items() if not p.get_subscription_count()]
    if not subscribed:
        _sleep(context, seconds)
        return []
    end = time.monotonic() + seconds
    while context.ok() and unmatched() and time.monotonic() < end:
        time.sleep(SLICE)
    missing = unmatched()
    if not missing:
        _sleep(context, MATCH_SETTLE)
    return missing


def _sleep(context: Context, seconds: float) -> None:
    end = time.monotonic() + seconds
    while context.ok():
        left = end - time.monotonic()
        if left <= 0.0:
            return
        time.sleep(min(left, SLICE))


def _play_once(context, path, publishers, clock_pub, rate, topics) -> int:
    first = None
    wall0 = 0.0
    last_clock = None
    count = 0
    for topic, _, stamp, data in read_raw(path, topics):
        if not context.ok():
            break
        if first is None:
            first, wall0 = stamp, time.monotonic()
        _sleep(context, wall0 + (stamp - first) / 1e9 / rate - time.monotonic())
        if clock_pub is not None and (last_clock is None or stamp - last_clock >= CLOCK_STEP_NS):
            clock_pub.publish(_clock(stamp))
            last_clock = stamp
        publishers[topic].publish(data)
        count += 1
    return count


def _clock(stamp_ns: int) -> Clock:
    msg = Clock()
    msg.clock.sec, msg.clock.nanosec = divmod(stamp_ns, 1_000_000_000)
    return msg
