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
A change to the stroke (a parameter change, or several at once through the node's
set_parameters_atomically service, as `ros2 param load` and the designer send them) is
checked against the limits first (a refused one changes nothing and says why), takes
effect at the next cycle boundary and is announced on /crawler/gait at once. Where the
new stroke starts from another shape, a transition within the limits runs first
(core.transition): an epoch of its own, announced with the new stroke's.

~/pause (std_srvs/SetBool): true pauses at the next cycle boundary, holding the shape
there (nothing more is sent: the last command stands); false resumes from it, with a
change accepted meanwhile (through its transition). A stopped node holds its last
shape as well: it sends nothing on the way out.
"""

from collections import deque
from dataclasses import dataclass
import os
import time
from typing import List, Optional

from crawler_ros.core import hardware
from crawler_ros.core import params as schema
from crawler_ros.core import transition as path
from crawler_ros.core.contract import GaitDescription, GaitSchedule, GaitTransition, stamp_ns
from crawler_ros.core.schedule import Schedule
from crawler_ros.nodes import cdr
from crawler_ros.nodes.collector import CollectorPauses
from crawler_ros.nodes.commands import CommandOutputs, joint_names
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
from std_srvs.srv import SetBool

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
        # friction.*: the law commands.max_force is checked against (the params file's)
        self.declare_crawler_parameters(('body', 'gait', 'sim', 'commands', 'friction'),
                                        fixed=('friction',))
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
        self.after = None    # in a transition: the epoch it leads to (params, start, cycle)
        self.epoch = 0
        # ~/pause: asked (at the next boundary), then paused there (held_ns: its stamp)
        self.pausing = False
        self.held_ns = None
        self.create_service(SetBool, '~/pause', self._on_pause)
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

    def check_params(self, params: dict) -> None:
        """Check the stroke, its joints and limits as it would be sent (nothing clipped)."""
        super().check_params(params)
        joint_names(params)
        _, schedule = hardware.check_stroke(params)
        if getattr(self, 'started', False):
            self._transition_to(schedule, params)

    def _transition_to(self, schedule, params: dict):
        """Return the checked transition from the shape at the next boundary, or None."""
        # the shape at the next boundary: the running stroke's first, or, in a transition,
        # the first of the stroke it leads to (a change then waits for its first boundary)
        leaving = self.after_schedule if self.after is not None else self.schedule
        lengths, rates = schedule.sample(0)
        found = path.plan(leaving.sample(0)[0], lengths, rates, params)
        if found is not None:
            path.check(found, schema.build_friction(params), params)
        return found

    def _new_epoch(self, params: dict, start_ns: int, first_cycle: int):
        self.params = dict(params)
        self.commands.configure(params)
        self.stroke, self.schedule = hardware.check_stroke(params)
        self.setpoint = cdr.joint_state_template(self.stroke.n_segments)
        self.start_ns, self.first_cycle, self.index = start_ns, first_cycle, 0
        self.after = None

    def _enter_transition(self, found, params: dict, start_ns: int, first_cycle: int):
        """Run `found` from start_ns; the epoch of `params` follows at its end."""
        self.schedule, self.start_ns, self.index = found, start_ns, 0
        self.first_cycle = first_cycle
        self.after = (params, start_ns + found.period_ns, first_cycle)
        self.get_logger().info(f'transition: {found.samples} setpoints over '
                               f'{found.period_ns / 1e9!r} s to the new stroke')

    @property
    def after_schedule(self) -> Schedule:
        """Return the schedule of the epoch a running transition leads to."""
        return hardware.check_stroke(self.after[0])[1]

    def _publish_gait(self, params: dict, start_ns: int, first_cycle: int, epoch: int,
                      found=None, held_ns=None):
        stroke, schedule = hardware.check_stroke(params)
        lead = None
        if found is not None:
            lead = GaitTransition(epoch - 1, start_ns - found.period_ns,
                                  GaitSchedule(found.period_ns, found.offsets_ns),
                                  tuple(found.sample(0)[0].tolist()),
                                  tuple(found.end.tolist()))
        description = GaitDescription(
            kind=stroke.kind, stroke=stroke.describe(),
            # the hardware limits too: crawler identify designs experiments within them
            params={k: v for k, v in params.items()
                    if k.split('.')[0] in ('body', 'gait') or k in hardware.LIMITS},
            rate=params['gait.rate'], fast=self.fast, cycles=params['gait.cycles'],
            epoch=epoch, start_ns=start_ns, first_cycle=first_cycle, run=self.run,
            schedule=GaitSchedule(schedule.period_ns, schedule.offsets_ns), transition=lead,
            held_ns=held_ns)
        self.gait_pub.publish(String(data=description.to_json()))

    def on_parameters_applied(self, params: dict) -> None:
        """Announce the new gait now, for the next cycle boundary, and switch there."""
        self.params['gait.cycles'] = params['gait.cycles']
        if self.finished:
            return    # every setpoint is sent: no boundary is left to switch at
        if self.held_ns is not None:
            # paused: the change is checked now and applies when the gait resumes
            found = self._transition_to(hardware.check_stroke(params)[1], params)
            self.pending = (params, None, self.first_cycle + self.index // self.schedule.samples,
                            found)
            self.get_logger().info('stroke change accepted: it applies on resuming')
            return
        if not self.started or (self.index == 0 and self.after is None):
            # nothing sent of this epoch yet: it is replaced where it starts
            self._new_epoch(params, self.start_ns, self.first_cycle)
            if self.started:
                self.epoch += 1
                self._publish_gait(params, self.start_ns, self.first_cycle, self.epoch)
            return
        found = self._transition_to(hardware.check_stroke(params)[1], params)
        boundary_ns, cycle = self._next_boundary()
        start_ns = boundary_ns + (found.period_ns if found is not None else 0)
        self.pending = (params, boundary_ns, cycle, found)
        self.epoch += 2 if found is not None else 1
        self._publish_gait(params, start_ns, cycle, self.epoch, found)
        self.get_logger().info(f'stroke change accepted: it applies at the cycle boundary '
                               f'{boundary_ns} ns' + (
                                   f', after a {found.period_ns / 1e9!r} s transition'
                                   if found is not None else ''))

    def _on_pause(self, request, response):
        answer = self._pause() if request.data else self._resume()
        response.success, response.message = answer
        self.get_logger().info(response.message)
        return response

    def _pause(self):
        """Ask for a pause at the next cycle boundary: (accepted, what happens)."""
        if self.finished:
            return False, 'not paused: the gait is done'
        if not self.started:
            return False, 'not paused: the gait has not started'
        if self.held_ns is not None or self.pausing:
            return True, 'already paused' if self.held_ns is not None else 'already pausing'
        self.pausing = True
        return True, f'pausing at the cycle boundary {self._next_boundary()[0]} ns'

    def _resume(self):
        """Resume from the shape held (a change accepted meanwhile through its transition)."""
        if self.pausing:
            self.pausing = False
            return True, 'pause cancelled: running on'
        if self.held_ns is None:
            return True, 'not paused: running'
        step_ns = max(1, int(round(1e9 / self.params['gait.rate'])))
        start_ns = self.held_ns + step_ns
        if not self.fast:
            start_ns = max(start_ns, self.get_clock().now().nanoseconds)
        params, found = self.params, None
        cycle = self.first_cycle + self.index // self.schedule.samples
        if self.pending is not None:
            (params, _, _, found), self.pending = self.pending, None
        self.held_ns = None
        if found is None:
            self._new_epoch(params, start_ns, cycle)
            self.epoch += 1
        else:
            self._enter_transition(found, params, start_ns, cycle)
            self.epoch += 2
            start_ns += found.period_ns
        self._publish_gait(params, start_ns, cycle, self.epoch, found)
        self._pump()
        return True, f'resumed: the stroke starts again at {start_ns} ns'

    def _hold(self, stamp: int):
        """Paused at the boundary just sent: announce the epoch held there."""
        self.pausing, self.held_ns = False, stamp
        self.epoch += 1
        self._publish_gait(self.params, self.start_ns, self.first_cycle, self.epoch,
                           held_ns=stamp)
        self.get_logger().info(f'paused at the cycle boundary {stamp} ns: holding the shape')

    def _next_boundary(self):
        """Return (stamp, cycles done) of the next cycle boundary not yet sent."""
        if self.after is not None:
            # in a transition: the first boundary of the epoch it leads to
            params, start_ns, first_cycle = self.after
            return start_ns + self.after_schedule.period_ns, first_cycle + 1
        samples = self.schedule.samples
        boundary = -(-self.index // samples) * samples
        return (self.schedule.stamp_ns(boundary, self.start_ns),
                self.first_cycle + boundary // samples)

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
        if self.finished or self.held_ns is not None:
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
            while (len(self.in_flight) < FAST_WINDOW and not self._halted()
                   and not self._recorder_lags()):
                stamp = self._publish_next()
                self.in_flight.append(stamp)
                self.unrecorded.append(stamp)
        else:
            now = self.get_clock().now().nanoseconds
            while not self._halted() and self._next_stamp() <= now:
                self._publish_next()
            # fire at the next stamp, not up to a period after it (a periodic timer drifts
            # against the schedule and a setpoint would wait for the following tick)
            self.timer.timer_period_ns = max(self._next_stamp() - now, MIN_WAIT_NS)
            self.timer.reset()

    def _halted(self) -> bool:
        """Tell whether nothing more is sent for now: done, or paused."""
        return self.finished or self.held_ns is not None

    def _on_progress(self, msg: DiagnosticArray):
        self.last_progress_at = time.monotonic()

    def _estimator_quiet(self) -> float:
        """Seconds without progress while cycles go on (two cycles' grace), or 0.0."""
        if self.last_progress_at is None or self._halted() or not self.started:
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
        if self.after is not None and self.index == samples:
            self._new_epoch(*self.after)    # the transition's end: the new stroke's first
        elif self.index > 0 and self.index % samples == 0:
            done = self.first_cycle + self.index // samples
            cycles = self.params['gait.cycles']
            if self.pausing and not (cycles and done >= cycles):
                # the boundary's setpoint goes out, then nothing: a change waits for resume
                return self._send(hold=True)
            if self.pending is not None:
                (params, boundary_ns, cycle, found), self.pending = self.pending, None
                if found is None:
                    self._new_epoch(params, boundary_ns, cycle)
                else:
                    self._enter_transition(found, params, boundary_ns, cycle)
            cycles = self.params['gait.cycles']
            if cycles and done >= cycles:
                self.finished = True
                self.get_logger().info(f'{done} cycles done')
        return self._send()

    def _send(self, hold: bool = False) -> int:
        """Publish setpoint `index` and step on; `hold`: then pause there."""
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
        if hold:
            self._hold(stamp)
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
                   'done' if self.finished else
                   f'paused at {self.held_ns} ns, holding the shape' if self.held_ns is not None
                   else 'publishing')
        values = {'published': self.published, 'epoch': self.epoch, 'run': self.run,
                  'cycle': self.first_cycle + self.index // self.schedule.samples,
                  'in_flight': len(self.in_flight), 'finished': self.finished,
                  'paused': self.held_ns is not None,
                  'peers_gone': ' '.join(gone), 'peers_silent': ' '.join(silent),
                  **CollectorPauses.watch().values()}
        self.health.publish(level, message, values)


def main(args: Optional[List[str]] = None) -> int:
    """Run the gait generator node; return the exit code."""
    return spin_node(GaitGenerator, args=args)


if __name__ == '__main__':
    raise SystemExit(main())
