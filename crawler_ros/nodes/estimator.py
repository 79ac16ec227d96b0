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
estimator: measured progress per cycle against the paper's predictions.

Cycles come from the gait's schedule on /crawler/gait; x from /crawler/odom (the
simulator's, or a robot's: any rate, stamps, QoS). The friction in force is the
simulator's (/crawler/config), else this node's parameters. One DiagnosticArray per
finished cycle goes to /crawler/progress (keys: docs/interfaces.md, plus `uncertainty` and
`samples`), and one to /crawler/summary (`crawler/summary`: the running summary). With a
twin (/crawler/twin/odom), a `crawler/twin` status per cycle on /crawler/twin/progress gives
the RMS deviation of the measured trajectory from the twin's.
"""

from collections import deque
import dataclasses
from dataclasses import dataclass
import math
import time
from typing import Iterable, List, Optional, Tuple

from crawler_ros.core import identify
from crawler_ros.core import params as schema
from crawler_ros.core.comparison import identified_law
from crawler_ros.core.contract import IdentifiedLaw, SimulatorConfig, TwinCycle
from crawler_ros.core.estimation import CycleTracker, friction_of, within
from crawler_ros.core.friction import Friction
from crawler_ros.core.schedule import NS
from crawler_ros.nodes import cdr
from crawler_ros.nodes.diagnostics import diagnostic_array, Health, OK, status, WARN
from crawler_ros.nodes.gait_topic import received_gait
from crawler_ros.nodes.history import HistoryReader
from crawler_ros.nodes.liveness import heartbeat, PeerWatch
from crawler_ros.nodes.parameters import ParameterMixin
from crawler_ros.nodes.qos import LATCHED_QOS, PROGRESS_QOS, SENSOR_QOS, STATE_QOS
from crawler_ros.nodes.silence import SILENCE, silence
from crawler_ros.nodes.spin import GracefulNode, spin_node, SpinSettings
from crawler_ros.nodes.timers import steady_timer
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import ReliabilityPolicy
from rclpy.time import Time
from std_msgs.msg import String

TRAJECTORY = 20000  # measured and twin samples kept for the twin's comparison
# Live identification fits the latest cycles, on the 1 s diagnostics tick (a fit is
# milliseconds to a fraction of a second: not on the odometry's path)
IDENTIFY_CYCLES = 200


@dataclass(frozen=True)
class EstimatorSettings:
    """
    The estimator's parameters, as it reads them.

    Attributes:
        friction: its own friction law (the simulator's /crawler/config takes precedence).
        tolerance: estimator.tolerance, relative.
        clock_offset_ns: estimator.clock_offset, added to every odometry stamp [ns].
        use_receive_time: stamp odometry with its receive time instead of its header's.
    """

    friction: Friction
    tolerance: float
    clock_offset_ns: int
    use_receive_time: bool

    @classmethod
    def of(cls, params: dict) -> 'EstimatorSettings':
        """Read the settings from the parameters (ParamError if the law is not one)."""
        return cls(schema.build_friction(params), params['estimator.tolerance'],
                   int(round(params['estimator.clock_offset'] * NS)),
                   params['estimator.use_receive_time'])


class Estimator(ParameterMixin, GracefulNode, Node):
    """Segments odometry into cycles and compares each with the theory."""

    Settings = EstimatorSettings
    # nothing here is latency-bound: 5 ms between executor wake-ups
    spin_settings = SpinSettings(batch_pause=0.005)

    def __init__(self, **kwargs):
        super().__init__('estimator', namespace=kwargs.pop('namespace', 'crawler'), **kwargs)
        self.declare_crawler_parameters(('friction', 'estimator'))
        self.tracker = CycleTracker()
        self.friction = self.settings.friction
        self.friction_source = 'estimator parameters'
        self.published = 0
        self.warned = 0
        self.progress_pub = self.create_publisher(DiagnosticArray, 'progress',
                                                  PROGRESS_QOS)
        # beside progress (one status per message there, for its readers): the running
        # summary, and the twin's deviation; recorded like progress
        self.summary_pub = self.create_publisher(DiagnosticArray, 'summary',
                                                 PROGRESS_QOS)
        self.twin_pub = self.create_publisher(DiagnosticArray, 'twin/progress',
                                              PROGRESS_QOS)
        # the substrate identified from the cycles so far (core.identify, as crawler identify)
        self.identified_pub = self.create_publisher(DiagnosticArray, 'identified',
                                                    PROGRESS_QOS)
        self.observations = deque(maxlen=IDENTIFY_CYCLES)
        self.predictor = identify.Predictor()  # the strokes seen, built once
        self.observed = self.identified = 0   # cycles observed, and observed at the last fit
        self.observed_stamp = None
        self.health = Health(self, 'progress')
        self.create_subscription(String, 'config', self._on_config, LATCHED_QOS)
        self.create_subscription(String, 'gait', self._on_gait, LATCHED_QOS)
        # history: the opening sample of cycle 1 cannot be missed (duplicates are harmless)
        self.odom_reader = HistoryReader(self, Odometry, 'odom', self._on_odom, raw=True,
                                         quiet=True)
        self.best_effort = None
        self.best_effort_matched = 0
        self._match_best_effort()
        steady_timer(self, 0.1, self._match_best_effort)
        # transient local: the twin's first samples are not lost to a late match
        self.create_subscription(Odometry, 'twin/odom', self._on_twin, STATE_QOS,
                                 raw=True)
        self.measured = deque(maxlen=TRAJECTORY)
        self.odometry_samples = 0
        self.twin = deque(maxlen=TRAJECTORY)
        self.twin_pending = deque()
        steady_timer(self, 1.0, self._publish_diagnostics)
        self.peers = PeerWatch(self, ('simulator', 'gait_generator'))
        heartbeat(self)
        self.gait_end_ns = None
        self.last_odom_at = self.last_stamp_ns = None
        self.first_odom_at = self.last_closed_at = None

    def check_params(self, params: dict) -> None:
        """Check that friction.* build a law (2.1) for the twin."""
        schema.build_friction(params)

    def on_parameters_applied(self, params: dict) -> None:
        """Take the new friction.* for the twin unless the simulator's config gave one."""
        if self.friction_source == 'estimator parameters':
            self.friction = self.settings.friction

    def _on_config(self, msg: String):
        try:
            self.friction = friction_of(SimulatorConfig.from_json(msg.data))
            self.friction_source = 'simulator /crawler/config'
        except (ValueError, TypeError) as error:
            self.get_logger().warn(f'ignoring malformed /crawler/config: {error}')

    def _on_gait(self, msg: String):
        gait = received_gait(self, msg)
        if gait is None:
            return
        self.gait_end_ns = gait.end_ns()
        self._publish(self.tracker.set_gait(gait, self.friction))

    def _match_best_effort(self):
        """Add a best-effort reader once a best-effort odometry publisher is on the graph."""
        if self.best_effort is not None:
            return
        topic = self.odom_reader.readers[0].topic_name
        offers = self.get_publishers_info_by_topic(topic)
        if any(o.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for o in offers):
            self.best_effort = self.create_subscription(
                Odometry, topic, self._on_odom, SENSOR_QOS, raw=True,
                event_callbacks=SubscriptionEventCallbacks(matched=self._on_best_effort_matched))
            self.get_logger().info(f'best-effort odometry publisher on {topic}: reading it '
                                   'with sensor data QoS')

    def _on_best_effort_matched(self, event):
        self.best_effort_matched = event.current_count

    def odometry_publishers(self) -> int:
        """Count the odometry publishers one of our readers is matched to (QoS and all)."""
        return max(self.odom_reader.matched + [self.best_effort_matched])

    def _stamp(self, header_ns: int) -> int:
        """Return the sample's time on the ROS clock: header stamp (or receive time) + offset."""
        if self.settings.use_receive_time:
            header_ns = self.get_clock().now().nanoseconds
        return header_ns + self.settings.clock_offset_ns

    def _on_odom(self, data: bytes):
        stamp, x1 = cdr.odometry_stamp_x(data)
        stamp = self._stamp(stamp)
        now = time.monotonic()
        if self.first_odom_at is None:
            self.first_odom_at = now
        self.last_odom_at, self.last_stamp_ns = now, stamp
        if math.isfinite(x1):
            self.odometry_samples += 1
            self.measured.append((stamp, x1))
            self._publish(self.tracker.add(stamp, x1, self.friction))

    def _on_twin(self, data: bytes):
        stamp, x1 = cdr.odometry_stamp_x(data)
        if not self.twin or stamp > self.twin[-1][0]:
            self.twin.append((stamp, x1))
        self._compare_twin()

    def _compare_twin(self):
        """For each closed cycle the twin has covered: RMS of measured minus twin."""
        while self.twin_pending and self.twin and self.twin[-1][0] >= self.twin_pending[0][2]:
            cycle, start, end = self.twin_pending.popleft()
            deviation = twin_deviation(self.measured, self.twin, start, end)
            if deviation is None:
                continue
            twin = TwinCycle(cycle, *deviation, stamp_ns=end)
            self.twin_pub.publish(diagnostic_array(
                Time(nanoseconds=end).to_msg(),
                [status(twin.STATUS, OK, twin.message(), twin.to_pairs())]))

    def _publish(self, results: list):
        tolerance = self.settings.tolerance
        first = len(self.tracker.closed) - len(results)
        for index, result in enumerate(results):
            agrees = within(result, tolerance)
            level = OK if agrees else WARN
            message = result.message()
            if not agrees:
                self.warned += 1
                self.get_logger().warn(f'{message}: relative error {result.rel_error!r} '
                                       f'above tolerance {tolerance!r}')
            else:
                self.get_logger().info(message)
            summary = dataclasses.replace(
                self.tracker.summary(tolerance, upto=first + index + 1),
                cycle_reported=result.cycle)
            summary_level = OK if summary.agrees else WARN
            stamp = Time(nanoseconds=result.stamp_ns).to_msg()
            self.progress_pub.publish(diagnostic_array(
                stamp, [status(result.STATUS, level, message, result.to_pairs())]))
            self.summary_pub.publish(diagnostic_array(
                stamp, [status(summary.STATUS, summary_level, summary.message(),
                               summary.to_pairs())]))
            self.published += 1
            self.last_closed_at = time.monotonic()
            self.twin_pending.append((result.cycle, round(result.t_start * NS),
                                      result.stamp_ns))
            self._observe(result, stamp)
        if results:
            self._compare_twin()

    def _observe(self, result, stamp):
        epoch = self.tracker.epoch_of(result.stamp_ns)
        if epoch is not None:
            self.observations.append({'params': epoch.params, 'measured': result.measured,
                                      'uncertainty': result.uncertainty})
            self.observed += 1
            self.observed_stamp = stamp

    def _identify(self):
        """Fit the law of the friction in force to the cycles observed since the last fit."""
        if self.observed == self.identified:
            return
        self.identified = self.observed
        model = identify.default_model(self.friction)
        try:  # every model the cycles admit, compared: 3 fits at most (core.comparison)
            law = identified_law(list(self.observations), model, self.friction, design=False,
                                 predictor=self.predictor)
        except (ValueError, ArithmeticError, np.linalg.LinAlgError) as error:
            law = IdentifiedLaw(model, len(self.observations), reason=str(error))
        # information, not a verdict: the progress and the summary judge the cycles
        self.identified_pub.publish(diagnostic_array(
            self.observed_stamp, [status(law.STATUS, OK, law.message(), law.to_pairs())]))

    def _stuck(self) -> float:
        """Seconds odometry has flowed without closing a cycle (beyond two periods), or 0."""
        if self.last_odom_at is None or time.monotonic() - self.last_odom_at > SILENCE:
            return 0.0
        if self.gait_end_ns is not None and self.last_stamp_ns >= self.gait_end_ns:
            return 0.0  # the gait is done: nothing more to close
        gait = self.tracker.gait
        period = gait.period_ns / NS if gait is not None else 1.0
        since = max(self.first_odom_at, self.last_closed_at or self.first_odom_at)
        stuck = time.monotonic() - since
        return stuck if stuck > 2.0 * period else 0.0

    def _waiting(self) -> bool:
        """Odometry flows, the gait is not done, and nothing has closed since it started."""
        return (self.last_odom_at is not None and self.last_closed_at is None
                and not (self.gait_end_ns is not None
                         and self.last_stamp_ns >= self.gait_end_ns))

    def _publish_diagnostics(self):
        self._identify()
        silent = silence(self.last_odom_at, self.last_stamp_ns, self.gait_end_ns)
        stuck = self._stuck()
        gone, quiet = self.peers.gone(), self.peers.silent()
        missed = self.tracker.missed
        level = WARN if missed or silent or gone or quiet or stuck else OK
        reason = self.tracker.obstacle or 'no boundary bracketed yet'
        message = (f'no odometry for {silent:.1f} s' if silent else
                   f'odometry arrives but no cycle closed for {stuck:.1f} s: {reason}'
                   if stuck else
                   f'lost {", ".join(gone)}' if gone else
                   f'{", ".join(quiet)} silent (heartbeat deadline missed)' if quiet else
                   f'{missed} cycle(s) missed' if missed else
                   f'waiting for a cycle to close: {reason}' if self._waiting() else 'ok')
        values = {'cycles': self.published, 'warnings': self.warned, 'missed_cycles': missed,
                  'resyncs': self.tracker.resyncs, 'reordered': self.tracker.reordered,
                  'runs': len(self.tracker.runs),
                  'friction_source': self.friction_source, 'peers_gone': ' '.join(gone),
                  'peers_silent': ' '.join(quiet), 'obstacle': self.tracker.obstacle,
                  'best_effort_reader': self.best_effort is not None,
                  'odometry_samples': self.odometry_samples,
                  'odometry_publishers': self.odometry_publishers()}
        self.health.publish(level, message, values)


def twin_deviation(measured: Iterable[Tuple[int, float]], twin: Iterable[Tuple[int, float]],
                   start_ns: int, end_ns: int) -> Optional[Tuple[float, int]]:
    """
    RMS of measured x minus the twin's over [start_ns, end_ns], their origins aligned.

    The twin's x is interpolated linearly to the measured stamps it brackets; the mean
    difference (the two origins, a material point other than x1) is removed. Returns
    (the RMS [m], the measured samples compared), None without data.
    """
    reference = [(t, x) for t, x in twin if start_ns - NS <= t <= end_ns + NS]
    if len(reference) < 2:
        return None
    # only where the twin has samples on both sides (no extrapolation)
    low, high = max(start_ns, reference[0][0]), min(end_ns, reference[-1][0])
    samples = [(t, x) for t, x in measured if low <= t <= high]
    if len(samples) < 2:
        return None
    t = np.array([s for s, _ in samples], dtype=float)
    x = np.array([v for _, v in samples])
    tt = np.array([s for s, _ in reference], dtype=float)
    xt = np.array([v for _, v in reference])
    difference = x - np.interp(t, tt, xt)
    difference -= difference.mean()
    return float(np.sqrt(np.mean(difference ** 2))), len(t)


def main(args: Optional[List[str]] = None) -> int:
    """Run the estimator node; return the exit code."""
    return spin_node(Estimator, args=args)


if __name__ == '__main__':
    raise SystemExit(main())
