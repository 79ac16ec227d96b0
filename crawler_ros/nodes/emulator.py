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
emulator: a stand-in for a crawling robot and its position sensor (tests and demos).

It takes the gait generator's commands (setpoints, or a forward_command_controller's
Float64MultiArray on `commands`), moves a crawler of its own law (emulator.tau_minus ...,
not friction.*) exactly with the core, and publishes odometry on `odom` as a real
sensor does: its own jittered rate, latency, Gaussian noise, dropped samples, a clock
offset, best-effort QoS (sensor data). Remap `odom` onto the robot's topic.
"""

from dataclasses import dataclass
import time
from typing import List, Optional

from crawler_ros.core import params as schema
from crawler_ros.core.contract import ContractError, GaitDescription, stamp_ns
from crawler_ros.core.friction import Friction
from crawler_ros.core.schedule import NS
from crawler_ros.core.sensor import Body, SensorModel
from crawler_ros.nodes.diagnostics import Health, OK
from crawler_ros.nodes.parameters import ParameterMixin
from crawler_ros.nodes.qos import LATCHED_QOS, LIVE_QOS, SETPOINT_QOS
from crawler_ros.nodes.spin import GracefulNode, spin_node
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data, QoSProfile
from rclpy.time import Time
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String

SENSOR_QOS = QoSProfile(history=qos_profile_sensor_data.history, depth=100,
                        reliability=qos_profile_sensor_data.reliability,
                        durability=qos_profile_sensor_data.durability)
HOLD = 0.1  # [s] without a command, outside the gait's plan: the actuators hold still
UNPLANNED = 0.5  # [s] before a plan is known: a command may still be on its way
STALLED = 5.0  # [s] without a command even within the plan: the robot stands


def emulated_law(params: dict) -> Friction:
    """Return the emulated robot's own law (emulator.tau_minus ...); ParamError if not one."""
    try:
        return Friction(params['emulator.tau_minus'], params['emulator.tau_plus'],
                        params['emulator.mu_minus'], params['emulator.mu_plus'])
    except ValueError as error:
        raise schema.ParamError(str(error)) from None


def sensor_of(params: dict) -> SensorModel:
    """Return the emulated sensor (emulator.rate ...); ParamError naming a bad value."""
    try:
        return SensorModel(params['emulator.rate'], params['emulator.jitter'],
                           params['emulator.noise'], params['emulator.latency_min'],
                           params['emulator.latency_max'], params['emulator.drop'],
                           params['emulator.clock_offset'], params['emulator.point'])
    except ValueError as error:
        raise schema.ParamError(str(error)) from None


@dataclass(frozen=True)
class EmulatorSettings:
    """
    The emulated robot and its sensor, from emulator.*, body.* and commands.*.

    Attributes:
        sensor: the sensor model (rate, jitter, noise, latency, drops, clock offset, point).
        law: the robot's own substrate (emulator.tau_minus ..., not friction.*).
        seed: the sensor's random seed (read at start).
        segments: body.segments.
        length: body.length [m] (read at start: the body's rest lengths).
        zero_offset: commands.zero_offset [m]: a command plus it is a length.
        silent_at_rest: emulator.silent_at_rest: no odometry before the first command.
    """

    sensor: SensorModel
    law: Friction
    seed: int
    segments: int
    length: float
    zero_offset: float
    silent_at_rest: bool = False

    @classmethod
    def of(cls, params: dict) -> 'EmulatorSettings':
        """Read the settings from the parameters (ParamError naming a bad one)."""
        return cls(sensor_of(params), emulated_law(params), params['emulator.seed'],
                   params['body.segments'], params['body.length'],
                   params['commands.zero_offset'], params['emulator.silent_at_rest'])


class Emulator(ParameterMixin, GracefulNode, Node):
    """A crawler of its own substrate, measured by a noisy, late, jittered sensor."""

    Settings = EmulatorSettings

    def __init__(self, **kwargs):
        super().__init__('emulator', namespace=kwargs.pop('namespace', 'crawler'), **kwargs)
        self.declare_crawler_parameters(('body', 'commands', 'emulator'))
        settings = self.settings
        self.sensor = settings.sensor
        self.rng = np.random.default_rng(settings.seed)
        segments = settings.segments
        self.offset_m = settings.zero_offset
        self.body = Body(settings.law, [settings.length / segments] * segments,
                         self.get_clock().now().nanoseconds)
        self._warm_up()
        self.last_command_at = time.monotonic()
        self.release_ns = 0
        # (release time, measurement time) [ns]: late by the latency, and held until a
        # command covers the measurement time
        self.pending = []
        self.counts = {'commands': 0, 'rejected': 0, 'late': 0, 'published': 0, 'dropped': 0,
                       'silent': 0}
        self.first_command_ns = None  # the stamp of the first command taken
        # a reliable reader does not match (a best-effort writer cannot serve it): no warning
        self.odom_pub = self.create_publisher(
            Odometry, 'odom', SENSOR_QOS,
            event_callbacks=PublisherEventCallbacks(incompatible_qos=lambda event: None))
        self.health = Health(self, 'robot emulator')
        # transient local, like the simulator: setpoints sent before the match still come
        self.create_subscription(JointState, 'setpoints', self._on_setpoint,
                                 SETPOINT_QOS)
        self.create_subscription(Float64MultiArray, 'commands', self._on_array,
                                 LIVE_QOS)
        # the plan: within it a late command is waited for, not taken for a halt
        self.plan = None
        self.create_subscription(String, 'gait', self._on_gait, LATCHED_QOS)
        self.next_sample_ns = self.get_clock().now().nanoseconds + int(NS / self.sensor.rate)
        self.timer = self.create_timer(1.0 / self.sensor.rate, self._measure)
        self.create_timer(1.0, self._publish_diagnostics)

    def _warm_up(self):
        # the core's first integration loads its compiled kernel (0.5 s, seconds under
        # load): done now, not on the gait's first command, or the sensor stops meanwhile
        lengths = np.asarray(self.body.history[-1][1])
        body = Body(self.body.friction, lengths, 0)
        body.command(NS // 100, lengths * 1.01)
        body.at(NS // 200)

    def check_params(self, params: dict) -> None:
        """Check that `params` build the emulator's settings (law, sensor model)."""
        EmulatorSettings.of(params)

    def on_parameters_applied(self, params: dict) -> None:
        """Take the new sensor model and friction law (tau, mu) at once."""
        self.sensor = self.settings.sensor
        self.body.friction = self.settings.law

    def _on_gait(self, msg: String):
        try:
            gait = GaitDescription.from_json(msg.data)
        except ContractError:
            self.plan = None
            return
        # a change is announced before it applies: the plan starts with the run's first
        start = gait.begin_ns
        if self.plan is not None and self.plan[2] == gait.run:
            start = min(start, self.plan[0])
        self.plan = (start, gait.end_ns(), gait.run)
        self.last_command_at = time.monotonic()  # its commands are due: wait for them

    def _holds(self, t_ns: int, now_ns: int) -> bool:
        """Tell whether the body is at rest at t_ns after its last command."""
        quiet = time.monotonic() - self.last_command_at
        if self.plan is None:
            # no gait known yet: one may be starting, its first commands on their way
            return quiet > HOLD and now_ns - t_ns > UNPLANNED * NS
        if t_ns < self.plan[0]:
            return True  # before the gait's first setpoint: at rest
        if quiet > STALLED:
            return True  # no commands any more: the robot stands
        end = self.plan[1]
        return end is not None and self.body.stamp_ns >= end and quiet > HOLD

    def _on_setpoint(self, msg: JointState):
        stamp = stamp_ns(msg.header.stamp)
        self._command(stamp, msg.position)

    def _on_array(self, msg: Float64MultiArray):
        # a forward_command_controller has no stamp: the command applies on arrival
        lengths = np.asarray(msg.data, dtype=float) + self.offset_m
        self._command(self.get_clock().now().nanoseconds, lengths)

    def _command(self, stamp: int, lengths):
        lengths = np.asarray(lengths, dtype=float)
        if len(lengths) != len(self.body.history[-1][1]) or not np.all(
                np.isfinite(lengths)) or np.any(lengths <= 0.0):
            self.counts['rejected'] += 1
            return
        if self.body.command(stamp, lengths):
            self.counts['commands'] += 1
            if self.first_command_ns is None:
                self.first_command_ns = stamp
            self.last_command_at = time.monotonic()
        else:
            self.counts['late'] += 1  # not after the last command: ignored
        self._flush()

    def _measure(self):
        """Sensor ticks up to now: measured on the sensor's own clock, released late."""
        now = self.get_clock().now().nanoseconds
        # a sensor samples on its own clock: a late timer (a loaded machine) delays the
        # samples, as a buffered link does, but leaves no gap in them
        while self.next_sample_ns <= now:
            latency = self.rng.uniform(self.sensor.latency_min, self.sensor.latency_max)
            # a serial link keeps the order: never released before the previous sample
            self.release_ns = max(self.next_sample_ns + int(latency * NS), self.release_ns)
            self.pending.append((self.release_ns, self.next_sample_ns))
            self.next_sample_ns += int(self.sensor.next_interval(self.rng) * NS)
        self._flush()  # what is due now goes out: released at a tick, as by a driver's loop
        self.timer.timer_period_ns = max(self.next_sample_ns - now, 1_000_000)
        self.timer.reset()

    def _flush(self):
        now = self.get_clock().now().nanoseconds
        if self.settings.silent_at_rest:
            self._hold_back(now)
        last = self.body.stamp_ns
        while self.pending and self.pending[0][0] <= now and (
                self.pending[0][1] <= last or self._holds(self.pending[0][1], now)):
            _, t = self.pending.pop(0)
            holding = t > last
            x = self.body.at(min(t, last) if holding else t, self.sensor.point)
            if x is None:
                continue
            if self.rng.uniform() < self.sensor.drop:
                self.counts['dropped'] += 1
                continue
            msg = Odometry()
            stamp = t + int(round(self.sensor.clock_offset * NS))
            msg.header.stamp = Time(nanoseconds=max(stamp, 0)).to_msg()
            msg.header.frame_id, msg.child_frame_id = 'odom', 'base_link'
            msg.pose.pose.position.x = x + float(self.rng.normal(0.0, self.sensor.noise))
            self.odom_pub.publish(msg)
            self.counts['published'] += 1

    def _hold_back(self, now: int):
        """Hold back what was measured before the first command: a robot silent at rest."""
        start = self.first_command_ns
        while self.pending and (start is None and self.pending[0][0] <= now
                                or start is not None and self.pending[0][1] < start):
            self.pending.pop(0)
            self.counts['silent'] += 1

    def _publish_diagnostics(self):
        self.health.publish(OK, 'emulating', dict(self.counts, law=repr(self.body.friction)))


def main(args: Optional[List[str]] = None) -> int:
    """Run the emulator node; return the exit code."""
    return spin_node(Emulator, args=args)


if __name__ == '__main__':
    raise SystemExit(main())
