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
The bag-to-tracker feed: a bag's config, gait and odometry through the estimator's tracker.

Fed as the estimator node feeds it, in bag order: each `config` sets the friction in force
(the first one holds from the start: a bag does not hold the node's own parameters, and
`crawler run` gives every node the same), each `gait` adds an epoch, each odometry sample
(stamp plus the clock offset; a non-finite x is skipped, as the node skips it) may close
cycles. `crawler bag replay` (bag/reestimate.py), `crawler identify` (`bag_observations`)
and `crawler report` read bags through this one feed. No rclpy.
"""

from array import array
from dataclasses import dataclass, field
import math
from pathlib import Path
from typing import Optional, Tuple, Union

from crawler_ros.bag.errors import BagError
from crawler_ros.bag.names import CrawlerTopics
from crawler_ros.bag.reader import BagSummary, expect_type, read_messages, summary
from crawler_ros.core.contract import (ContractError, GaitDescription, NS, SimulatorConfig,
                                       stamp_ns)
from crawler_ros.core.estimation import CycleTracker, friction_of
from crawler_ros.core.friction import Friction
from crawler_ros.core.sensor import seen, SeenOdometry

ODOMETRY, STRING = 'nav_msgs/msg/Odometry', 'std_msgs/msg/String'


@dataclass
class Fed:
    """
    What a bag gave the tracker.

    Attributes:
        bag: the bag directory.
        topics: the crawler's topics in it.
        odom_topic: the odometry read.
        tracker: the tracker, as the bag left it (its epochs, counts).
        results: the CycleResults, in the order they closed.
        friction: the law in force at the end.
        friction_source: where the law at the start came from.
        configured: the law of the first config, None without one.
        epochs: the gait descriptions taken.
        odometry: the odometry samples read.
        ignored: one line per malformed config or gait (the node ignores them too).
        stamps: the odometry's stamps [ns] (with the clock offset), increasing, and
        positions: its x [m] at them: what the sensor shows (`seen`).
    """

    bag: Path
    topics: CrawlerTopics
    odom_topic: str
    tracker: CycleTracker = field(default_factory=CycleTracker)
    results: list = field(default_factory=list)
    friction: Optional[Friction] = None
    friction_source: str = ''
    configured: Optional[Friction] = None
    epochs: int = 0
    odometry: int = 0
    ignored: list = field(default_factory=list)
    stamps: array = field(default_factory=lambda: array('q'))
    positions: array = field(default_factory=lambda: array('d'))

    def seen(self) -> Optional[SeenOdometry]:
        """Return the sensor the odometry shows (core.sensor.seen), None if too few samples."""
        try:
            return seen(self.stamps, self.positions)
        except ValueError:
            return None

    def observations(self) -> list:
        """
        Return each cycle as a fit observation (core.identify.fit).

        Returns:
            Per cycle: the parameters of its epoch, `measured`, `uncertainty` (None if
            unknown), `cycle` and `bag`.
        """
        found = []
        for result in self.results:
            epoch = self.tracker.epoch_of(result.stamp_ns)
            found.append({'params': epoch.params, 'measured': result.measured,
                          'uncertainty': result.uncertainty, 'cycle': result.cycle,
                          'bag': str(self.bag)})
        return found


def _config(text: str) -> Friction:
    return friction_of(SimulatorConfig.from_json(text))


def feed(info: BagSummary, odom_topic: Optional[str] = None,
         clock_offset: float = 0.0) -> Fed:
    """
    Feed a bag's config, gait and odometry to a new tracker, in bag order.

    Args:
        info: the bag's summary (bag.reader.summary).
        odom_topic: the odometry to read (a robot's), default the crawler's `odom`.
        clock_offset: seconds added to the odometry stamps (estimator.clock_offset).

    Returns:
        What the bag gave the tracker (no check that it gave anything).

    Raises:
        BagError: the bag cannot be read, or one of the topics has another type.
    """
    topics = CrawlerTopics.of(info)
    fed = Fed(info.path, topics, odom_topic or topics.odom)
    kinds = ((fed.odom_topic, ODOMETRY), (topics.gait, STRING), (topics.config, STRING))
    present = [topic for topic, msgtype in kinds if expect_type(info, topic, msgtype)]
    fed.friction, fed.friction_source = friction_of(SimulatorConfig({})), (
        f'defaults (no {topics.config})')
    if topics.config in present:
        for _, _, _, msg in read_messages(info.path, [topics.config]):
            try:
                fed.friction = fed.configured = _config(msg.data)
            except (ValueError, TypeError):
                continue
            fed.friction_source = f'the first {topics.config}, from the start'
            break
    offset = int(round(clock_offset * NS))
    for topic, _, timestamp, msg in read_messages(info.path, present) if present else ():
        if topic == fed.odom_topic:
            fed.odometry += 1
            stamp, x1 = stamp_ns(msg.header.stamp) + offset, float(msg.pose.pose.position.x)
            if math.isfinite(x1):
                if not fed.stamps or stamp > fed.stamps[-1]:
                    fed.stamps.append(stamp)
                    fed.positions.append(x1)
                fed.results += fed.tracker.add(stamp, x1, fed.friction)
            continue
        try:
            if topic == topics.config:
                fed.friction = _config(msg.data)
            else:
                fed.results += fed.tracker.set_gait(GaitDescription.from_json(msg.data),
                                                    fed.friction)
                fed.epochs += 1
        except (ContractError, ValueError, TypeError) as error:
            fed.ignored.append(f'{topic} at {timestamp} ns: {error}')
    return fed


def bag_observations(path: Union[str, Path], odom_topic: Optional[str] = None,
                     clock_offset: float = 0.0
                     ) -> Tuple[list, Optional[Friction], Optional[SeenOdometry]]:
    """
    Return the cycles of one bag as fit observations, its configured law and its sensor.

    Args:
        path: the bag directory.
        odom_topic: the odometry (a robot's), default the odom of the bag's namespace.
        clock_offset: seconds added to the odometry stamps (estimator.clock_offset).

    Returns:
        (Fed.observations(), the law of the bag's first config or None, the sensor its
        odometry shows or None: Fed.seen()).

    Raises:
        BagError: the bag cannot be read, has no such odometry or no usable gait.
    """
    info = summary(path)
    topics = CrawlerTopics.of(info)
    odom_topic = odom_topic or topics.odom
    if info.topic(odom_topic) is None:
        raise BagError(f'bag {info.path} has no {odom_topic} (--odom names the robot odometry '
                       'topic)')
    fed = feed(info, odom_topic, clock_offset)
    if not fed.tracker.epochs:
        raise BagError(f'bag {info.path} has no usable {topics.gait}: the strokes are unknown')
    return fed.observations(), fed.configured, fed.seen()
