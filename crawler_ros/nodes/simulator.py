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
simulator: integrates the setpoints exactly and publishes the body's state.

Each accepted setpoint closes an interval over which the lengths moved linearly from
the previous setpoint; the core integrates x1 over it exactly. Malformed setpoints
(wrong size, NaN or infinite, non-positive lengths, stamps not increasing) are
dropped, counted and reported on /diagnostics; the state never becomes NaN. Gaps in
the gait's schedule are counted as lost setpoints. In fast mode the simulator owns
time: it publishes /clock at each setpoint's stamp. One /clock per graph: a fast-mode
simulator that finds another /clock source before its first tick exits (code 2); one
that is the source already reports a newcomer on /diagnostics.
"""

from dataclasses import dataclass
import math
import time
from typing import Any, Dict, List, Optional, Tuple

from crawler_ros.core import frames, kernel
from crawler_ros.core import params as schema
from crawler_ros.core.balance import solve_velocity
from crawler_ros.core.contract import SimulatorConfig, stamp_ns
from crawler_ros.core.friction import Friction
from crawler_ros.core.integrate import integrate_interval
from crawler_ros.core.schedule import NS, Schedule
from crawler_ros.nodes import cdr, odom_tf
from crawler_ros.nodes.collector import CollectorPauses
from crawler_ros.nodes.diagnostics import ERROR, Health, OK, WARN
from crawler_ros.nodes.gait_topic import received_gait
from crawler_ros.nodes.history import HistoryReader
from crawler_ros.nodes.liveness import heartbeat, PeerWatch
from crawler_ros.nodes.parameters import ParameterMixin
from crawler_ros.nodes.qos import CLOCK_QOS, LATCHED_QOS, STATE_QOS
from crawler_ros.nodes.silence import silence
from crawler_ros.nodes.spin import GracefulNode, spin_node, SpinSettings
from crawler_ros.nodes.timers import steady_timer
from geometry_msgs.msg import Point
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import ColorRGBA, String
from std_srvs.srv import Trigger
from visualization_msgs.msg import Marker, MarkerArray

MARKER_PERIOD_NS = 50_000_000  # RViz needs 20 Hz, not every setpoint
JUMP_STRAIN = 0.5  # a step of more than 50 % of a length between setpoints is reported


def check_setpoint(msg: JointState,
                   segments: int) -> Tuple[Optional[np.ndarray], Optional[str], Optional[str]]:
    """Return (lengths [m], None, None) of a setpoint, or (None, kind, reason) to drop it."""
    if len(msg.position) != segments:
        return None, 'size', f'{len(msg.position)} lengths for {segments} segments'
    if msg.name and list(msg.name) != [f'segment_{i}' for i in range(segments)]:
        return None, 'names', f'joint names {list(msg.name)[:3]}... do not match'
    lengths = np.array(msg.position, dtype=float)
    low, high = float(lengths.min()), float(lengths.max())  # NaN propagates into both
    if not (math.isfinite(low) and math.isfinite(high)):
        return None, 'nonfinite', 'NaN or infinite length'
    if low <= 0.0:
        return None, 'nonpositive', f'non-positive length {low!r}'
    return lengths, None, None


@dataclass(frozen=True)
class SimulatorSettings:
    """
    The simulator's parameters, as it reads them.

    Attributes:
        friction: the law in force (a change applies from the next setpoint).
        segments: body.segments (read only).
        length: body.length, the reference length L [m].
        fast: sim.fast: it publishes /clock.
        odom_frame: the odometry frame, prefixed (frames.*; read at start).
        base_frame: the body frame, prefixed.
        publish_tf: publish odom -> base_link on /tf.
        config: what /crawler/config announces: every body.*, friction.*, sim.* and
            frames.* parameter.
    """

    friction: Friction
    segments: int
    length: float
    fast: bool
    odom_frame: str
    base_frame: str
    publish_tf: bool
    config: SimulatorConfig

    @classmethod
    def of(cls, params: dict) -> 'SimulatorSettings':
        """Read the settings from the parameters (ParamError if the law is not one)."""
        prefix = params['frames.tf_frame_prefix']
        return cls(schema.build_friction(params), params['body.segments'],
                   params['body.length'], params['sim.fast'],
                   frames.prefixed(prefix, params['frames.odom_frame_id']),
                   frames.prefixed(prefix, params['frames.base_frame_id']),
                   params['frames.publish_tf'],
                   SimulatorConfig({k: v for k, v in params.items()
                                    if k.split('.')[0] in ('body', 'friction', 'sim', 'frames')}))


class Simulator(ParameterMixin, GracefulNode, Node):
    """The crawler's body on the substrate, integrated exactly setpoint to setpoint."""

    Settings = SimulatorSettings

    def __init__(self, **kwargs):
        super().__init__('simulator', namespace=kwargs.pop('namespace', 'crawler'),
                         **kwargs)
        self.declare_crawler_parameters(('body', 'friction', 'sim', 'frames'))
        self.segments = self.settings.segments
        self.fast = self.settings.fast
        # fast mode is throughput, not latency: take the setpoints in batches; real time
        # is the latency path (CRAWLER_EXECUTOR=events, spin.make_executor)
        self.spin_settings = SpinSettings(batch_pause=0.003 if self.fast else 0.0,
                                          events_executor=not self.fast)
        # load the compiled kernel now (0.2 to 0.5 s from its cache), not at the first
        # setpoint, where it held the stream that long (a p99 of 200 ms at 1 kHz)
        kernel.warm()
        self.friction = self.settings.friction
        self.odom_pub = self.create_publisher(Odometry, 'odom', STATE_QOS)
        self.joint_pub = self.create_publisher(JointState, 'joint_states', STATE_QOS)
        self.marker_pub = self.create_publisher(MarkerArray, 'markers', 10)
        self.config_pub = self.create_publisher(String, 'config', LATCHED_QOS)
        self.health = Health(self, 'setpoints')
        self.clock_pub = (self.create_publisher(Clock, '/clock', CLOCK_QOS)
                          if self.fast else None)
        # history: setpoints sent before this reader matched are not lost
        self.setpoint_reader = HistoryReader(self, JointState, 'setpoints', self._on_setpoint)
        self.create_subscription(String, 'gait', self._on_gait, LATCHED_QOS)
        self.create_service(Trigger, '~/reset', self._on_reset)
        steady_timer(self, 1.0, self._publish_diagnostics)
        self.counts = dict.fromkeys(('received', 'integrated', 'size', 'names', 'nonfinite',
                                     'nonpositive', 'out_of_order', 'lost', 'resets',
                                     'duplicates', 'jumps'), 0)
        self.last_reason = ''
        self.odom_frame, self.base_frame = self.settings.odom_frame, self.settings.base_frame
        self._odom = cdr.odometry_template(self.odom_frame, self.base_frame)
        self.tf = (odom_tf.OdomTf(self, self.odom_frame, self.base_frame)
                   if self.settings.publish_tf else None)
        self._joints = cdr.joint_state_template(self.segments)
        self._clock_bytes = cdr.ClockBytes()
        self.schedule = None
        self.gait_end_ns = None
        self.last_setpoint_at = None
        self.peers = PeerWatch(self, ('gait_generator',))
        heartbeat(self)
        self._reset_state()
        self._publish_config()

    def _reset_state(self):
        self.x1 = 0.0
        self.velocity = 0.0
        self.lengths = None
        self.stamp_ns = None
        self.expected_index = None
        self.last_marker_ns = -MARKER_PERIOD_NS

    def check_params(self, params: Dict[str, Any]) -> None:
        """Check that the parameters build a friction law (ParamError if not)."""
        schema.build_friction(params)

    def on_parameters_applied(self, params: Dict[str, Any]) -> None:
        """Take the new law from the next setpoint on, and announce it on config."""
        self.friction = self.settings.friction
        self.get_logger().info(f'friction now {self.friction.as_dict()}; applies from the '
                               'next setpoint')
        self._publish_config()

    def _publish_config(self):
        self.config_pub.publish(String(data=self.settings.config.to_json()))

    def _on_gait(self, msg: String):
        gait = received_gait(self, msg)
        if gait is None:
            return
        timing = gait.schedule
        self.schedule = (Schedule(timing.period_ns, timing.offsets_ns, None, None),
                         gait.start_ns)
        self.gait_end_ns = gait.end_ns()
        self.expected_index = None

    def _drop(self, kind: str, reason: str):
        self.counts[kind] += 1
        self.last_reason = reason
        self.get_logger().warn(f'dropped setpoint: {reason}', throttle_duration_sec=1.0)

    def clock_rivals(self) -> list:
        """Return the other nodes that publish /clock (fully qualified names)."""
        own = (self.get_name(), self.get_namespace())
        return sorted(f'{i.node_namespace.rstrip("/")}/{i.node_name}'
                      for i in self.get_publishers_info_by_topic('/clock')
                      if (i.node_name, i.node_namespace) != own)

    def _on_setpoint(self, msg: JointState):
        if self.clock_pub is not None and self.stamp_ns is None and self.clock_rivals():
            raise SystemExit(f'{self.get_fully_qualified_name()}: error: /clock is already '
                             f'published by {", ".join(self.clock_rivals())}: one clock per '
                             'graph, a second fast-mode crawler is refused (use another '
                             'ROS_DOMAIN_ID, or real time)')
        self.counts['received'] += 1
        self.last_setpoint_at = time.monotonic()
        lengths, kind, reason = check_setpoint(msg, self.segments)
        if lengths is None:
            self._drop(kind, reason)
            return
        stamp = stamp_ns(msg.header.stamp)
        if stamp < 0:
            self._drop('out_of_order', f'stamp {stamp} ns is before time 0')
            return
        if stamp == self.stamp_ns and np.array_equal(lengths, self.lengths):
            self.counts['duplicates'] += 1  # the same message by a second reader
            return
        if self.stamp_ns is not None and stamp <= self.stamp_ns:
            self._drop('out_of_order', f'stamp {stamp} ns not after {self.stamp_ns} ns')
            return
        self._count_lost(stamp)
        rates = np.zeros(self.segments)
        if self.lengths is not None:
            jump = float((np.abs(lengths - self.lengths) / self.lengths).max())
            if jump > JUMP_STRAIN:
                # integrated all the same (exactly), but nobody commands this on purpose
                self.counts['jumps'] += 1
                self.last_reason = f'a length changed by {jump:.0%} in one setpoint'
                self.get_logger().warn(self.last_reason, throttle_duration_sec=1.0)
            duration = (stamp - self.stamp_ns) / NS
            step, velocity, rates, trouble = self._integrate(lengths, duration)
            if trouble:
                self._drop('nonfinite', trouble)
                return
            self.x1 += step
            self.velocity = velocity
        self.lengths, self.stamp_ns = lengths, stamp
        self.counts['integrated'] += 1
        self._publish_state(msg.header.stamp, rates)

    def _integrate(self, lengths, duration: float):
        """Step and velocity over the interval to `lengths`, or why they do not exist."""
        with np.errstate(all='ignore'):
            rates = (lengths - self.lengths) / duration
            if not np.all(np.isfinite(rates)):
                return 0.0, 0.0, rates, 'the length rates overflow'
            try:
                step = integrate_interval(self.lengths, lengths, duration, self.friction)
                velocity = solve_velocity(lengths, rates, self.friction)
            except (ArithmeticError, ValueError) as error:
                # finite lengths whose forces overflow a double: nothing to integrate
                return 0.0, 0.0, rates, f'the interval cannot be integrated: {error}'
        if not (math.isfinite(step) and math.isfinite(velocity)):
            return 0.0, 0.0, rates, f'integration gave {step!r}, velocity {velocity!r}'
        return step, velocity, rates, ''

    def _count_lost(self, stamp: int):
        if self.schedule is None:
            return
        schedule, start = self.schedule
        index = schedule.index_of(stamp, start)
        if index is None:
            return
        if self.expected_index is not None and index > self.expected_index:
            self.counts['lost'] += index - self.expected_index
            self.last_reason = f'{index - self.expected_index} setpoint(s) lost before ' \
                               f'stamp {stamp} ns'
        self.expected_index = index + 1

    def _publish_state(self, stamp, rates):
        # serialised templates, patched: building an Odometry costs more than integrating
        # the interval it reports
        odom, joints = self._odom, self._joints
        odom.set_stamp(self.stamp_ns)
        odom.set_double('x', self.x1)
        odom.set_double('velocity', self.velocity)
        self.odom_pub.publish(odom.data())
        joints.set_stamp(self.stamp_ns)
        joints.set_array('position', self.lengths)
        joints.set_array('velocity', rates)
        self.joint_pub.publish(joints.data())
        if self.clock_pub is not None:
            self.clock_pub.publish(self._clock_bytes.data(self.stamp_ns))
        if self.tf is not None:
            self.tf.publish(self.x1, self.stamp_ns)
        if self.stamp_ns - self.last_marker_ns >= MARKER_PERIOD_NS:
            self.last_marker_ns = self.stamp_ns
            self.marker_pub.publish(self._markers(stamp, rates))

    def _markers(self, stamp, rates) -> MarkerArray:
        """Draw the body as a line list, each segment coloured by its strain."""
        marker = Marker()
        marker.header.stamp = stamp
        marker.header.frame_id = self.odom_frame
        marker.ns, marker.id, marker.type = 'crawler', 0, Marker.LINE_LIST
        marker.scale.x = 0.02
        marker.pose.orientation.w = 1.0
        reference = self.settings.length / self.segments
        joints = self.x1 + np.concatenate([[0.0], np.cumsum(self.lengths)])
        for i in range(self.segments):
            strain = float(np.clip(self.lengths[i] / reference - 1.0, -1.0, 1.0))
            colour = ColorRGBA(r=max(strain, 0.0) * 4.0, g=0.5, b=max(-strain, 0.0) * 4.0,
                               a=1.0)
            marker.points += [Point(x=float(joints[i])), Point(x=float(joints[i + 1]))]
            marker.colors += [colour, colour]
        return MarkerArray(markers=[marker])

    def _on_reset(self, request, response):
        self._reset_state()
        self.counts['resets'] += 1
        response.success, response.message = True, 'body reset: x1 = 0, waiting for a setpoint'
        self.get_logger().info(response.message)
        return response

    def _publish_diagnostics(self):
        dropped = sum(self.counts[k] for k in ('size', 'names', 'nonfinite', 'nonpositive',
                                               'out_of_order'))
        trouble = dropped or self.counts['lost'] or self.counts['jumps']
        silent = silence(self.last_setpoint_at, self.stamp_ns, self.gait_end_ns)
        gone, quiet = self.peers.gone(), self.peers.silent()
        rivals = self.clock_rivals() if self.clock_pub is not None else []
        level = (ERROR if rivals else
                 WARN if trouble or silent or gone or quiet else OK)
        message = (f'another /clock source: {", ".join(rivals)}' if rivals else
                   f'no setpoint for {silent:.1f} s' if silent else
                   f'lost {", ".join(gone)}' if gone else
                   f'{", ".join(quiet)} silent (heartbeat deadline missed)' if quiet else
                   'ok' if level == OK else self.last_reason)
        values = dict(self.counts, dropped=dropped, x1=self.x1, peers_gone=' '.join(gone),
                      peers_silent=' '.join(quiet), **CollectorPauses.watch().values())
        self.health.publish(level, message, values)


def main(args: Optional[List[str]] = None) -> int:
    """Run the simulator until SIGINT or SIGTERM."""
    return spin_node(Simulator, args=args)


if __name__ == '__main__':
    raise SystemExit(main())
