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
gait_generator: publishes the stroke's segment-length setpoints.

Real time: each setpoint is published when the clock reaches its stamp. Fast mode:
stamps start at 0 and setpoints go out as fast as the simulator acknowledges them
(its odometry carries the setpoint's stamp), a bounded window in flight, and, when a
recorder runs, as fast as it records them (its ~/recorded stamp), so none is lost.
A change to the stroke takes effect at the next cycle boundary and is re-published
on /crawler/gait.
"""

from collections import deque
from dataclasses import dataclass
import os
import time

from crawler_ros.core import hardware
from crawler_ros.core import params as schema
from crawler_ros.core.contract import GaitDescription, GaitSchedule, stamp_ns
from crawler_ros.core.schedule import Schedule
from crawler_ros.nodes import cdr
from crawler_ros.nodes.collector import CollectorPauses
from crawler_ros.nodes.commands import check_limits, CommandOutputs
from crawler_ros.nodes.diagnostics import Health, OK, WARN
from crawler_ros.nodes.drain import drain
from crawler_ros.nodes.liveness import heartbeat, PeerWatch
from crawler_ros.nodes.parameters import ParameterMixin
from crawler_ros.nodes.qos import LATCHED_QOS, PROGRESS_QOS, SETPOINT_QOS, STATE_QOS
from crawler_ros.nodes.silence import SILENCE
from crawler_ros.nodes.spin import GracefulNode, spin_node, SpinSettings
from crawler_ros.nodes.timers import steady_timer
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Header, String

# Setpoints in flight in fast mode: far below the QoS depth, enough to keep a pipeline.
FAST_WINDOW = 1000
# Fast mode: how long [s] the simulator's odometry history may take to arrive once matched
HISTORY_SETTLE = 0.3
# Real time: the shortest timer wait [ns]; a setpoint already due goes out at once.
MIN_WAIT_NS = 50_000
# Setpoints published but not yet in the bag, in fast mode with a recorder running: the
# recorder must not fall a QoS depth behind (it would lose messages).
RECORDER_WINDOW = 3000


@dataclass(frozen=True)
class GaitGeneratorSettings:
    """
    The gait generator's parameters that are not the gait (the gait is `params`).

    Attributes:
        fast: sim.fast.
        params: every body.*, gait.*, sim.* and commands.* parameter (a change to the
            stroke applies at the next cycle boundary).
    """

    fast: bool
    params: dict

    @classmethod
    def of(cls, params: dict) -> 'GaitGeneratorSettings':
        """Read the settings from the parameters."""
        return cls(params['sim.fast'], dict(params))


class GaitGenerator(ParameterMixin, GracefulNode, Node):
    """Turns the configured stroke into a stream of stamped JointState setpoints."""

    Settings = GaitGeneratorSettings

    def __init__(self, **kwargs):
        super().__init__('gait_generator', namespace=kwargs.pop('namespace', 'crawler'),
                         **kwargs)
        self.declare_crawler_parameters(('body', 'gait', 'sim', 'commands'))
        self.fast = self.settings.fast
        # fast mode is throughput, not latency: take the setpoints in batches; real time
        # is the latency path (CRAWLER_EXECUTOR=events, spin.make_executor)
        self.spin_settings = SpinSettings(batch_pause=0.003 if self.fast else 0.0,
                                          events_executor=not self.fast)
        self.gait_pub = self.create_publisher(String, 'gait', LATCHED_QOS)
        self.setpoint_pub = self.create_publisher(JointState, 'setpoints',
                                                  SETPOINT_QOS)
        # the controllers' commands (nodes/commands.py), after the limits were checked
        self.commands = CommandOutputs(self, self.settings.params)
        self.pending = None
        self.epoch = 0
        self.in_flight = deque()
        self.published = 0
        self.last_ack = time.monotonic()
        self.health = Health(self, 'setpoints')
        steady_timer(self, 1.0, self._publish_diagnostics)
        self.peers = PeerWatch(self, ('simulator', 'estimator', 'recorder'))
        heartbeat(self)
        # the estimator answers every cycle: its silence shows long before the DDS lease ends
        self.last_progress_at = None
        self.create_subscription(DiagnosticArray, 'progress', self._on_progress,
                                 PROGRESS_QOS)
        self.started = False
        self.finished = False
        # tells a restart from a stroke change: the estimator numbers a new run's cycles on
        self.run = f'{time.time_ns()}-{os.getpid()}'
        self.matched_at = None
        self.resume_after_ns = -1
        self._new_epoch(self.settings.params, start_ns=0, first_cycle=0)
        if self.fast:
            # transient local: an acknowledgement sent before we matched still arrives
            self.odom_sub = self.create_subscription(Odometry, 'odom', self._on_odom,
                                                     STATE_QOS, raw=True)
            self.unrecorded = deque()
            self.recorded_ns = -1
            self.recorded_sub = self.create_subscription(Header, 'recorder/recorded',
                                                         self._on_recorded,
                                                         LATCHED_QOS)
            self.timer = steady_timer(self, 0.01, self._pump)
        else:
            self.timer = self.create_timer(1.0 / max(self.params['gait.rate'], 1.0),
                                           self._pump)

    def check_params(self, params: dict):
        super().check_params(params)
        stroke = schema.build_stroke(params)
        check_limits(Schedule.of(stroke, params['gait.rate']), params)

    def _new_epoch(self, params: dict, start_ns: int, first_cycle: int):
        self.params = dict(params)
        self.commands.configure(params)
        self.stroke = schema.build_stroke(params)
        self.schedule = Schedule.of(self.stroke, params['gait.rate'])
        self.setpoint = cdr.joint_state_template(self.stroke.n_segments)
        self.start_ns, self.first_cycle, self.index = start_ns, first_cycle, 0

    def _publish_gait(self, params: dict, start_ns: int, first_cycle: int, epoch: int):
        stroke = schema.build_stroke(params)
        schedule = Schedule.of(stroke, params['gait.rate'])
        description = GaitDescription(
            kind=stroke.kind, stroke=stroke.describe(),
            # the hardware limits too: crawler identify designs experiments within them
            params={k: v for k, v in params.items()
                    if k.split('.')[0] in ('body', 'gait') or k in hardware.LIMITS},
            rate=params['gait.rate'], fast=self.fast, cycles=params['gait.cycles'],
            epoch=epoch, start_ns=start_ns, first_cycle=first_cycle, run=self.run,
            schedule=GaitSchedule(schedule.period_ns, schedule.offsets_ns))
        self.gait_pub.publish(String(data=description.to_json()))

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

    def _on_odom(self, data: bytes):
        self._acknowledge(data)
        drain(self.odom_sub, lambda taken, info: self._acknowledge(taken))
        self._pump()

    def _acknowledge(self, data: bytes):
        stamp, _ = cdr.odometry_stamp_x(data)
        if not self.started:
            # the simulator's history: a restarted generator resumes after its last stamp
            self.resume_after_ns = max(self.resume_after_ns, stamp)
            return
        while self.in_flight and self.in_flight[0] <= stamp:
            self.in_flight.popleft()
            self.last_ack = time.monotonic()

    def _on_recorded(self, msg: Header):
        self.recorded_ns = stamp_ns(msg.stamp)
        while self.unrecorded and self.unrecorded[0] <= self.recorded_ns:
            self.unrecorded.popleft()
        self._pump()

    def _recorder_lags(self) -> bool:
        """Fast mode: a running recorder is a window behind (a vanished one is not waited for)."""
        if len(self.unrecorded) < RECORDER_WINDOW:
            return False
        # not its liveliness: a recorder stopped for a while must still get every setpoint
        if self.recorded_sub.get_publisher_count() == 0:
            self.unrecorded.clear()
            return False
        return True

    def _pump(self):
        if self.finished:
            return
        if not self.started:
            # a robot and its twin must both be matched, or one sees the stroke late
            readers = (self.setpoint_pub.get_subscription_count()
                       + int(self.commands.listened()))
            if readers < max(1, self.params['gait.wait_readers']):
                return
            if self.fast and self.odom_sub.get_publisher_count() == 0:
                return  # the acknowledgements must be able to reach us
            if self.fast and self._recorder_unmatched():
                return  # a recorder listens: pace on it from the first setpoint
            if self.fast and not self._history_settled():
                return
            self.started = True
            if not self.fast:
                self.start_ns = self.get_clock().now().nanoseconds
            elif self.resume_after_ns >= 0:
                # sim time goes on: start at the first cycle boundary after the last stamp
                period = self.schedule.period_ns
                self.start_ns = (self.resume_after_ns // period + 1) * period
                self.get_logger().info(f'the simulator has integrated up to '
                                       f'{self.resume_after_ns} ns: resuming at '
                                       f'{self.start_ns} ns')
            self._publish_gait(self.params, self.start_ns, self.first_cycle, self.epoch)
            self.get_logger().info(f'{self.stroke.kind}: {self.schedule.samples} setpoints '
                                   f'per {self.stroke.period!r} s cycle')
        if self.fast:
            while (len(self.in_flight) < FAST_WINDOW and not self.finished
                   and not self._recorder_lags()):
                stamp = self._publish_next()
                self.in_flight.append(stamp)
                self.unrecorded.append(stamp)
        else:
            now = self.get_clock().now().nanoseconds
            while not self.finished and self._next_stamp() <= now:
                self._publish_next()
            # fire at the next stamp, not up to a period after it (a periodic timer drifts
            # against the schedule and a setpoint would wait for the following tick)
            self.timer.timer_period_ns = max(self._next_stamp() - now, MIN_WAIT_NS)
            self.timer.reset()

    def _on_progress(self, msg: DiagnosticArray):
        self.last_progress_at = time.monotonic()

    def _estimator_quiet(self) -> float:
        """Seconds without progress while cycles go on (two cycles' grace), or 0.0."""
        if self.last_progress_at is None or self.finished or not self.started:
            return 0.0
        quiet = time.monotonic() - self.last_progress_at
        limit = max(SILENCE, 2.5 * self.stroke.period)
        return quiet if quiet > limit and not self.fast else 0.0

    def _recorder_unmatched(self) -> bool:
        """
        Fast mode: our recorder reads the setpoints but its ~/recorded has not reached us.

        Only the recorder of our own namespace paces us: another crawler's recorder told
        to record our topics is not waited for.
        """
        readers = self.get_subscriptions_info_by_topic(self.setpoint_pub.topic_name)
        recording = any(r.node_name == 'recorder' and r.node_namespace == self.get_namespace()
                        for r in readers)
        return recording and self.recorded_sub.get_publisher_count() == 0

    def _history_settled(self) -> bool:
        """Fast mode: give the simulator's odometry history a moment to arrive."""
        now = time.monotonic()
        if self.matched_at is None:
            self.matched_at = now
        return now - self.matched_at >= HISTORY_SETTLE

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
        setpoint = self.setpoint
        setpoint.set_stamp(stamp)
        setpoint.set_array('position', lengths)
        setpoint.set_array('velocity', rates)
        self.setpoint_pub.publish(setpoint.data())
        self.commands.send(self.schedule, self.index, self.start_ns)
        self.published += 1
        self.index += 1
        return stamp

    def _publish_diagnostics(self):
        stalled = (self.fast and self.in_flight and not self.finished
                   and time.monotonic() - self.last_ack > 2.0)
        waiting = not self.started
        gone, silent = self.peers.gone(), self.peers.silent()
        quiet = self._estimator_quiet()
        level = WARN if stalled or waiting or gone or silent or quiet else OK
        message = ('no acknowledgement from the simulator for '
                   f'{time.monotonic() - self.last_ack:.1f} s' if stalled else
                   'waiting for a setpoint subscriber' if waiting else
                   f'lost {", ".join(gone)}' if gone else
                   f'{", ".join(silent)} silent (heartbeat deadline missed)' if silent else
                   f'no progress from the estimator for {quiet:.1f} s' if quiet else
                   'done' if self.finished else 'publishing')
        values = {'published': self.published, 'epoch': self.epoch, 'run': self.run,
                  'cycle': self.first_cycle + self.index // self.schedule.samples,
                  'in_flight': len(self.in_flight), 'finished': self.finished,
                  'peers_gone': ' '.join(gone), 'peers_silent': ' '.join(silent),
                  **CollectorPauses.watch().values()}
        self.health.publish(level, message, values)


def main(args=None):
    return spin_node(GaitGenerator, args=args)


if __name__ == '__main__':
    raise SystemExit(main())
