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
import json
import math
import time

from crawler_ros.core import identify
from crawler_ros.core import params as schema
from crawler_ros.core.comparison import compare
from crawler_ros.core.contract import Coefficient
from crawler_ros.core.estimation import CycleTracker, within
from crawler_ros.core.schedule import NS
from crawler_ros.nodes import cdr, common
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
from rclpy.time import Time
from std_msgs.msg import String

# A best-effort reader (sensor data QoS, volatile) matches reliable and best-effort
# writers alike; it is added when a best-effort odometry publisher appears (rclpy 7.1.6
# has BEST_AVAILABLE too, but it is fixed when the reader is created).
SENSOR_QOS = QoSProfile(history=qos_profile_sensor_data.history, depth=1000,
                        reliability=ReliabilityPolicy.BEST_EFFORT,
                        durability=qos_profile_sensor_data.durability)
TRAJECTORY = 20000  # measured and twin samples kept for the twin's comparison
# Live identification fits the latest cycles, on the 1 s diagnostics tick (a fit is
# milliseconds to a fraction of a second: not on the odometry's path)
IDENTIFY_CYCLES = 200


class QuietHistoryReader(common.HistoryReader):
    """The history reader, without rclpy's warning when a best-effort source appears."""

    def _subscribe(self, topic: str, qos):
        index = len(self.readers)
        self.readers.append(self.node.create_subscription(
            self.msg_type, topic, lambda msg: self._on_message(index, msg), qos,
            raw=self.raw, event_callbacks=SubscriptionEventCallbacks(
                incompatible_qos=lambda event: None)))


class Estimator(common.ParameterMixin, common.GracefulNode, Node):
    """Segments odometry into cycles and compares each with the theory."""

    batch_pause = 0.005  # [s] between executor wake-ups: nothing here is latency-bound

    def __init__(self, **kwargs):
        super().__init__('estimator', namespace=kwargs.pop('namespace', 'crawler'), **kwargs)
        self.declare_crawler_parameters(('friction', 'estimator'))
        self.tracker = CycleTracker()
        self.friction = schema.build_friction(self.crawler_params())
        self.friction_source = 'estimator parameters'
        self.published = 0
        self.warned = 0
        self.progress_pub = self.create_publisher(DiagnosticArray, 'progress',
                                                  common.PROGRESS_QOS)
        # beside progress (one status per message there, for its readers): the running
        # summary, and the twin's deviation; recorded like progress
        self.summary_pub = self.create_publisher(DiagnosticArray, 'summary',
                                                 common.PROGRESS_QOS)
        self.twin_pub = self.create_publisher(DiagnosticArray, 'twin/progress',
                                              common.PROGRESS_QOS)
        # the substrate identified from the cycles so far (core.identify, as crawler identify)
        self.identified_pub = self.create_publisher(DiagnosticArray, 'identified',
                                                    common.PROGRESS_QOS)
        self.observations = deque(maxlen=IDENTIFY_CYCLES)
        self.predictor = identify.Predictor()  # the strokes seen, built once
        self.observed = self.identified = 0   # cycles observed, and observed at the last fit
        self.observed_stamp = None
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_subscription(String, 'config', self._on_config, common.LATCHED_QOS)
        self.create_subscription(String, 'gait', self._on_gait, common.LATCHED_QOS)
        # history: the opening sample of cycle 1 cannot be missed (duplicates are harmless)
        self.odom_reader = QuietHistoryReader(self, Odometry, 'odom', self._on_odom,
                                              raw=True)
        self.best_effort = None
        self._match_best_effort()
        common.steady_timer(self, 0.1, self._match_best_effort)
        # transient local: the twin's first samples are not lost to a late match
        self.create_subscription(Odometry, 'twin/odom', self._on_twin, common.STATE_QOS,
                                 raw=True)
        self.measured = deque(maxlen=TRAJECTORY)
        self.odometry_samples = 0
        self.twin = deque(maxlen=TRAJECTORY)
        self.twin_pending = deque()
        common.steady_timer(self, 1.0, self._publish_diagnostics)
        self.peers = common.PeerWatch(self, ('simulator', 'gait_generator'))
        common.heartbeat(self)
        self.gait_end_ns = None
        self.last_odom_at = self.last_stamp_ns = None
        self.first_odom_at = self.last_closed_at = None

    def check_params(self, params: dict):
        schema.build_friction(params)

    def on_parameters_applied(self, params: dict):
        if self.friction_source == 'estimator parameters':
            self.friction = schema.build_friction(params)

    def _on_config(self, msg: String):
        try:
            self.friction = schema.build_friction(dict(schema.DEFAULTS, **json.loads(msg.data)))
            self.friction_source = 'simulator /crawler/config'
        except (ValueError, TypeError) as error:
            self.get_logger().warn(f'ignoring malformed /crawler/config: {error}')

    def _on_gait(self, msg: String):
        try:
            gait = json.loads(msg.data)
            results = self.tracker.set_gait(gait, self.friction)
            self.gait_end_ns = common.gait_end_ns(gait)
        except (ValueError, KeyError, TypeError) as error:
            self.get_logger().warn(f'ignoring malformed /crawler/gait: {error!r}')
            return
        self._publish(results)

    def _match_best_effort(self):
        """Add a best-effort reader once a best-effort odometry publisher is on the graph."""
        if self.best_effort is not None:
            return
        topic = self.odom_reader.readers[0].topic_name
        offers = self.get_publishers_info_by_topic(topic)
        if any(o.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for o in offers):
            self.best_effort = self.create_subscription(Odometry, topic, self._on_odom,
                                                        SENSOR_QOS, raw=True)
            self.get_logger().info(f'best-effort odometry publisher on {topic}: reading it '
                                   'with sensor data QoS')

    def _stamp(self, header_ns: int) -> int:
        """Return the sample's time on the ROS clock: header stamp (or receive time) + offset."""
        if self.get_parameter('estimator.use_receive_time').value:
            header_ns = self.get_clock().now().nanoseconds
        offset = self.get_parameter('estimator.clock_offset').value
        return header_ns + int(round(offset * NS))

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
            values = twin_deviation(self.measured, self.twin, start, end)
            if values is None:
                continue
            self.twin_pub.publish(common.diagnostic_array(
                Time(nanoseconds=end).to_msg(),
                [common.status('crawler/twin', common.OK, f'cycle {cycle}: RMS deviation '
                               f'from the twin {values["twin_rms"]!r} m',
                               dict(twin_cycle=cycle, **values))]))

    def _publish(self, results):
        tolerance = self.get_parameter('estimator.tolerance').value
        first = len(self.tracker.closed) - len(results)
        for index, result in enumerate(results):
            agrees = within(result, tolerance)
            level = common.OK if agrees else common.WARN
            message = (f'cycle {result["cycle"]}: measured {result["measured"]!r} m, '
                       f'predicted {result["predicted"]!r} m, {result["equation"]}')
            if not agrees:
                self.warned += 1
                self.get_logger().warn(f'{message}: relative error {result["rel_error"]!r} '
                                       f'above tolerance {tolerance!r}')
            else:
                self.get_logger().info(message)
            result = dict(result)
            stamp_ns = result.pop('stamp_ns')
            summary = self.tracker.summary(tolerance, upto=first + index + 1)
            summary_level = common.OK if summary['agrees'] else common.WARN
            summary_text = (f'{summary["n"]} cycle(s): mean {summary["mean"]!r} m, std '
                            f'{summary["std"]!r} m, predicted {summary["predicted"]!r} m: '
                            + ('agrees' if summary['agrees'] else 'does not agree'))
            stamp = Time(nanoseconds=stamp_ns).to_msg()
            self.progress_pub.publish(common.diagnostic_array(
                stamp, [common.status('crawler/progress', level, message, result)]))
            self.summary_pub.publish(common.diagnostic_array(
                stamp, [common.status('crawler/summary', summary_level, summary_text,
                                      dict(summary, cycle_reported=result['cycle']))]))
            self.published += 1
            self.last_closed_at = time.monotonic()
            self.twin_pending.append((result['cycle'], round(result['t_start'] * NS),
                                      stamp_ns))
            self._observe(result, stamp_ns, stamp)
        if results:
            self._compare_twin()

    def _observe(self, result: dict, stamp_ns: int, stamp):
        # the cycle ends at stamp_ns: its epoch began before that
        begun = [start for start in self.tracker.epochs if start < stamp_ns]
        if begun:
            self.observations.append({'params': self.tracker.epochs[max(begun)].params,
                                      'measured': result['measured'],
                                      'uncertainty': result.get('uncertainty', -1.0)})
            self.observed += 1
            self.observed_stamp = stamp

    def _identify(self):
        """Fit the law of the friction in force to the cycles observed since the last fit."""
        if self.observed == self.identified:
            return
        self.identified = self.observed
        model = identify.default_model(self.friction)
        values = {'model': model, 'cycles': len(self.observations)}
        observations = list(self.observations)
        fit = None
        try:  # every model the cycles admit, compared: 3 fits at most (core.comparison)
            comparison, scores = compare(observations, self.predictor)
            if scores.scores[model].identified:
                fit = identify.fit_of(scores.solutions[model])
            else:
                reason = scores.scores[model].reason
        except (ValueError, ArithmeticError, np.linalg.LinAlgError) as error:
            comparison, reason = None, str(error)
        if fit is None:
            message = f'{model}: not identifiable yet: {reason}'
        else:
            message = f'{model}, {fit.cycles} cycle(s): ' + ', '.join(
                f'{name} {Coefficient(**entry).shown()}' for name, entry in fit.law.items())
            values['residual_rms'] = fit.residual_rms
            for name, entry in fit.law.items():
                for key in ('value', 'low', 'high'):
                    values[f'{name}.{key}'] = entry[key]
            for name, value in identify.normalised(self.friction).items():
                values[f'{name}.configured'] = value
        if comparison is not None:
            values.update(comparison.to_pairs())
        # information, not a verdict: the progress and the summary judge the cycles
        status = common.status('crawler/identified', common.OK, message, values)
        self.identified_pub.publish(common.diagnostic_array(self.observed_stamp, [status]))

    def _stuck(self) -> float:
        """Seconds odometry has flowed without closing a cycle (beyond two periods), or 0."""
        if self.last_odom_at is None or time.monotonic() - self.last_odom_at > common.SILENCE:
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
        silent = common.silence(self.last_odom_at, self.last_stamp_ns, self.gait_end_ns)
        stuck = self._stuck()
        gone, quiet = self.peers.gone(), self.peers.silent()
        missed = self.tracker.missed
        level = common.WARN if missed or silent or gone or quiet or stuck else common.OK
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
                  'odometry_samples': self.odometry_samples}
        self.diag_pub.publish(common.diagnostic_array(
            self.get_clock().now().to_msg(),
            [common.status(f'{self.get_fully_qualified_name()}: progress', level, message,
                           values)]))


def twin_deviation(measured, twin, start_ns: int, end_ns: int):
    """
    RMS of measured x minus the twin's over [start_ns, end_ns], their origins aligned.

    The twin's x is interpolated linearly to the measured stamps it brackets; the mean
    difference (the two origins, a material point other than x1) is removed. None
    without data.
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
    return {'twin_rms': float(np.sqrt(np.mean(difference ** 2))), 'twin_samples': len(t)}


def main(args=None):
    return common.spin_node(Estimator, args=args)


if __name__ == '__main__':
    raise SystemExit(main())
