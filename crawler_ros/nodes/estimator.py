"""
estimator: measured progress per cycle against the paper's predictions.

Cycles come from the gait's schedule on /crawler/gait; x1 from /crawler/odom. The
friction in force is the simulator's (/crawler/config), else this node's parameters.
One DiagnosticArray per finished cycle goes to /crawler/progress (keys of DESIGN.md).
"""

import json
import time

from crawler_ros.core import params as schema
from crawler_ros.core.estimation import CycleTracker
from crawler_ros.nodes import cdr, common
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.time import Time
from std_msgs.msg import String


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
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_subscription(String, 'config', self._on_config, common.LATCHED_QOS)
        self.create_subscription(String, 'gait', self._on_gait, common.LATCHED_QOS)
        # history: the opening sample of cycle 1 cannot be missed (duplicates are harmless)
        self.odom_reader = common.HistoryReader(self, Odometry, 'odom', self._on_odom,
                                                raw=True)
        common.steady_timer(self, 1.0, self._publish_diagnostics)
        self.peers = common.PeerWatch(self, ('simulator', 'gait_generator'))
        common.heartbeat(self)
        self.gait_end_ns = None
        self.last_odom_at = self.last_stamp_ns = None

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

    def _on_odom(self, data: bytes):
        stamp, x1 = cdr.odometry_stamp_x(data)
        self.last_odom_at, self.last_stamp_ns = time.monotonic(), stamp
        self._publish(self.tracker.add(stamp, x1, self.friction))

    def _publish(self, results):
        tolerance = self.get_parameter('estimator.tolerance').value
        for result in results:
            within = result['rel_error'] <= tolerance
            level = common.OK if within else common.WARN
            message = (f'cycle {result["cycle"]}: measured {result["measured"]!r} m, '
                       f'predicted {result["predicted"]!r} m, {result["equation"]}')
            if not within:
                self.warned += 1
                self.get_logger().warn(f'{message}: relative error {result["rel_error"]!r} '
                                       f'above tolerance {tolerance!r}')
            else:
                self.get_logger().info(message)
            result = dict(result)
            stamp = Time(nanoseconds=result.pop('stamp_ns')).to_msg()
            self.progress_pub.publish(common.diagnostic_array(
                stamp, [common.status('crawler/progress', level, message, result)]))
            self.published += 1

    def _publish_diagnostics(self):
        silent = common.silence(self.last_odom_at, self.last_stamp_ns, self.gait_end_ns)
        gone, quiet = self.peers.gone(), self.peers.silent()
        missed = self.tracker.missed
        level = common.WARN if missed or silent or gone or quiet else common.OK
        message = (f'no odometry for {silent:.1f} s' if silent else
                   f'lost {", ".join(gone)}' if gone else
                   f'{", ".join(quiet)} silent (heartbeat deadline missed)' if quiet else
                   f'{missed} cycle(s) missed' if missed else 'ok')
        values = {'cycles': self.published, 'warnings': self.warned, 'missed_cycles': missed,
                  'resyncs': self.tracker.resyncs, 'runs': len(self.tracker.runs),
                  'friction_source': self.friction_source, 'peers_gone': ' '.join(gone),
                  'peers_silent': ' '.join(quiet)}
        self.diag_pub.publish(common.diagnostic_array(
            self.get_clock().now().to_msg(),
            [common.status(f'{self.get_fully_qualified_name()}: progress', level, message,
                           values)]))


def main(args=None):
    return common.spin_node(Estimator, args=args)


if __name__ == '__main__':
    raise SystemExit(main())
