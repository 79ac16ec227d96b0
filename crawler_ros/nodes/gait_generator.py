"""
gait_generator: publishes the stroke's segment-length setpoints.

Real time: each setpoint is published when the clock reaches its stamp. Fast mode:
stamps start at 0 and setpoints go out as fast as the simulator acknowledges them
(its odometry carries the setpoint's stamp), a bounded window in flight, so none is
lost. A change to the stroke takes effect at the next cycle boundary and is
re-published on /crawler/gait.
"""

from collections import deque
import time

from crawler_ros.core import params as schema
from crawler_ros.core.schedule import Schedule
from crawler_ros.nodes import common
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.time import Time
from sensor_msgs.msg import JointState
from std_msgs.msg import String

# Setpoints in flight in fast mode: far below the QoS depth, enough to keep a pipeline.
FAST_WINDOW = 1000


class GaitGenerator(common.ParameterMixin, common.GracefulNode, Node):
    """Turns the configured stroke into a stream of stamped JointState setpoints."""

    def __init__(self, **kwargs):
        super().__init__('gait_generator', namespace=kwargs.pop('namespace', 'crawler'),
                         **kwargs)
        self.declare_crawler_parameters(('body', 'gait', 'sim'))
        self.fast = self.get_parameter('sim.fast').value
        self.gait_pub = self.create_publisher(String, 'gait', common.LATCHED_QOS)
        self.setpoint_pub = self.create_publisher(JointState, 'setpoints',
                                                  common.SETPOINT_QOS)
        self.pending = None
        self.epoch = 0
        self.in_flight = deque()
        self.published = 0
        self.last_ack = time.monotonic()
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_timer(1.0, self._publish_diagnostics)
        self.started = False
        self.finished = False
        self._new_epoch(self.crawler_params(), start_ns=0, first_cycle=0)
        if self.fast:
            # transient local: an acknowledgement sent before we matched still arrives
            self.odom_sub = self.create_subscription(Odometry, 'odom', self._on_odom,
                                                     common.STATE_QOS)
            self.timer = self.create_timer(0.01, self._pump)
        else:
            self.timer = self.create_timer(1.0 / max(self.params['gait.rate'], 1.0),
                                           self._pump)

    def _new_epoch(self, params: dict, start_ns: int, first_cycle: int):
        self.params = dict(params)
        self.stroke = schema.build_stroke(params)
        self.schedule = Schedule.of(self.stroke, params['gait.rate'])
        self.names = [f'segment_{i}' for i in range(self.stroke.n_segments)]
        self.start_ns, self.first_cycle, self.index = start_ns, first_cycle, 0

    def _publish_gait(self, params: dict, start_ns: int, first_cycle: int, epoch: int):
        stroke = schema.build_stroke(params)
        schedule = Schedule.of(stroke, params['gait.rate'])
        description = {
            'type': stroke.kind, 'stroke': stroke.describe(),
            'params': {k: v for k, v in params.items() if k.split('.')[0] in ('body', 'gait')},
            'rate': params['gait.rate'], 'fast': self.fast, 'epoch': epoch,
            'start_ns': start_ns, 'first_cycle': first_cycle, 'cycles': params['gait.cycles'],
            'schedule': schedule.describe()}
        self.gait_pub.publish(String(data=common.to_json(description)))

    def on_parameters_applied(self, params: dict):
        """Announce the new gait now, for the next cycle boundary, and switch there."""
        self.params['gait.cycles'] = params['gait.cycles']
        samples = self.schedule.samples
        boundary = -(-self.index // samples) * samples
        if not self.started or boundary == 0:
            self._new_epoch(params, self.start_ns, self.first_cycle)
            if self.started:
                self.epoch += 1
                self._publish_gait(params, self.start_ns, self.first_cycle, self.epoch)
            return
        self.pending = (params, self.schedule.stamp_ns(boundary, self.start_ns),
                        self.first_cycle + boundary // samples)
        self.epoch += 1
        self._publish_gait(*self.pending, epoch=self.epoch)
        self.get_logger().info(f'stroke change accepted: it applies at the cycle boundary '
                               f'{self.pending[1]} ns')

    def _on_odom(self, msg: Odometry):
        stamp = Time.from_msg(msg.header.stamp).nanoseconds
        while self.in_flight and self.in_flight[0] <= stamp:
            self.in_flight.popleft()
            self.last_ack = time.monotonic()
        self._pump()

    def _pump(self):
        if self.finished:
            return
        if not self.started:
            if self.setpoint_pub.get_subscription_count() == 0:
                return
            if self.fast and self.odom_sub.get_publisher_count() == 0:
                return  # the acknowledgements must be able to reach us
            self.started = True
            if not self.fast:
                self.start_ns = self.get_clock().now().nanoseconds
            self._publish_gait(self.params, self.start_ns, self.first_cycle, self.epoch)
            self.get_logger().info(f'{self.stroke.kind}: {self.schedule.samples} setpoints '
                                   f'per {self.stroke.period!r} s cycle')
        if self.fast:
            while len(self.in_flight) < FAST_WINDOW and not self.finished:
                self.in_flight.append(self._publish_next())
        else:
            now = self.get_clock().now().nanoseconds
            while not self.finished and self._next_stamp() <= now:
                self._publish_next()

    def _next_stamp(self) -> int:
        return self.schedule.stamp_ns(self.index, self.start_ns)

    def _publish_next(self) -> int:
        """Publish setpoint `index`; at a cycle boundary count it and apply changes."""
        samples = self.schedule.samples
        if self.index > 0 and self.index % samples == 0:
            done = self.first_cycle + self.index // samples
            if self.pending is not None:
                pending, self.pending = self.pending, None
                self._new_epoch(*pending)
            cycles = self.params['gait.cycles']
            if cycles and done >= cycles:
                self.finished = True
                self.get_logger().info(f'{done} cycles done')
        stamp = self._next_stamp()
        lengths, rates = self.schedule.sample(self.index)
        msg = JointState()
        msg.header.stamp = Time(nanoseconds=stamp).to_msg()
        msg.name = self.names
        msg.position = lengths.tolist()
        msg.velocity = rates.tolist()
        self.setpoint_pub.publish(msg)
        self.published += 1
        self.index += 1
        return stamp

    def _publish_diagnostics(self):
        stalled = (self.fast and self.in_flight and not self.finished
                   and time.monotonic() - self.last_ack > 2.0)
        waiting = not self.started
        level = common.WARN if stalled or waiting else common.OK
        message = ('no acknowledgement from the simulator for '
                   f'{time.monotonic() - self.last_ack:.1f} s' if stalled else
                   'waiting for a setpoint subscriber' if waiting else
                   'done' if self.finished else 'publishing')
        values = {'published': self.published, 'epoch': self.epoch,
                  'cycle': self.first_cycle + self.index // self.schedule.samples,
                  'in_flight': len(self.in_flight), 'finished': self.finished}
        self.diag_pub.publish(common.diagnostic_array(
            self.get_clock().now().to_msg(),
            [common.status(f'{self.get_fully_qualified_name()}: setpoints', level, message,
                           values)]))


def main(args=None):
    return common.spin_node(GaitGenerator, args=args)


if __name__ == '__main__':
    raise SystemExit(main())
