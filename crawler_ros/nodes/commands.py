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
Commands real hardware accepts, beside the setpoints: ros2_control's controllers.

A forward_command_controller takes std_msgs/Float64MultiArray (one command per setpoint
on `commands`); a joint_trajectory_controller takes trajectory_msgs/JointTrajectory (one
per cycle on `joint_trajectory`, stamped with the cycle's start, a point per setpoint).
An actuator's command is the segment's length minus `commands.zero_offset`. A stroke
beyond a limit (commands.min_length, max_length, max_rate) is refused before anything
is sent, with one line naming the limit; nothing is clipped.
"""

from builtin_interfaces.msg import Duration
from crawler_ros.core import hardware
from crawler_ros.core import params as schema
from crawler_ros.core.schedule import NS, Schedule
from rclpy.time import Time
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint


def joint_names(params: dict) -> list:
    """Return the actuators' joint names: commands.joints, else segment_0 ..."""
    segments = params['body.segments']
    text = params['commands.joints'].strip()
    if not text:
        return [f'segment_{i}' for i in range(segments)]
    names = [n.strip() for n in text.split(',')]
    if len(names) != segments or not all(names):
        raise schema.ParamError(f'commands.joints names {len(names)} joint(s) for '
                                f'body.segments = {segments}')
    return names


def check_limits(schedule: Schedule, params: dict) -> None:
    """Raise ParamError naming the joints or the first limit the stroke would exceed."""
    joint_names(params)
    hardware.check_limits(schedule, params)


class CommandOutputs:
    """The controller-facing publishers of the gait generator (commands.output)."""

    def __init__(self, node, params: dict):
        output = params['commands.output']
        self.forward = node.create_publisher(Float64MultiArray, 'commands', 100) if output in (
            'forward_command', 'all') else None
        self.trajectory = node.create_publisher(JointTrajectory, 'joint_trajectory', 10) if (
            output in ('joint_trajectory', 'all')) else None
        self.configure(params)

    def listened(self) -> bool:
        """Tell whether a controller reads one of these (the gait may start for it)."""
        return any(p is not None and p.get_subscription_count() > 0
                   for p in (self.forward, self.trajectory))

    def configure(self, params: dict) -> None:
        """Take the joint names and commands.zero_offset [m] of `params`."""
        self.names = joint_names(params)
        self.offset = params['commands.zero_offset']

    def send(self, schedule: Schedule, index: int, start_ns: int) -> None:
        """Send setpoint `index`: a forward command; a trajectory at each cycle's start."""
        lengths, _ = schedule.sample(index)
        if self.forward is not None:
            self.forward.publish(Float64MultiArray(data=[float(v) - self.offset
                                                         for v in lengths]))
        if self.trajectory is not None and index % schedule.samples == 0:
            self.trajectory.publish(self._cycle(schedule, index, start_ns))

    def _cycle(self, schedule, index: int, start_ns: int) -> JointTrajectory:
        msg = JointTrajectory()
        cycle_start = schedule.stamp_ns(index, start_ns)
        msg.header.stamp = Time(nanoseconds=cycle_start).to_msg()
        msg.joint_names = list(self.names)
        for j in range(1, schedule.samples + 1):  # to the next cycle's first setpoint
            lengths, rates = schedule.sample(index + j)
            offset = schedule.stamp_ns(index + j, start_ns) - cycle_start
            msg.points.append(JointTrajectoryPoint(
                positions=[float(v) - self.offset for v in lengths],
                velocities=[float(v) for v in rates],
                time_from_start=Duration(sec=offset // NS, nanosec=offset % NS)))
        return msg
