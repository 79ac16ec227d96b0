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
`crawler run --robot-odom TOPIC`: a real robot in the loop, with its digital twin.

The gait generator drives the robot (setpoints, or `--robot-commands TOPIC` as a
ros2_control command, commands.output); the simulator runs beside it as the twin, on the
same setpoints, publishing the exact prediction on /crawler/twin/odom and
/crawler/twin/joint_states; the estimator reads the robot's odometry (remapped onto
TOPIC) and, per cycle, the RMS deviation from the twin. run.py calls these helpers.
"""

from crawler_ros.core import params as schema


def add_arguments(run):
    run.add_argument('--robot-odom', metavar='TOPIC',
                     help="a real robot's odometry (nav_msgs/Odometry, any QoS): the "
                     'estimator reads it, the simulator runs beside it as the twin')
    run.add_argument('--robot-commands', metavar='TOPIC',
                     help='with --robot-odom: also send the stroke as ros2_control commands '
                     'on TOPIC (commands.output: forward_command unless joint_trajectory)')


def node_args(args, params: dict, name: str, recording: bool = False) -> list:
    """Extra --ros-args of node `name` with a robot in the loop ([] without one)."""
    if not args.robot_odom:
        return []
    if name == 'gait_generator':
        # the twin, the recorder and the robot (setpoints or a controller) all matched:
        # a robot matched late would miss the start of the stroke its twin follows
        wait = ['-p', f'gait.wait_readers:={2 + int(recording)}']
        return wait + _command_args(args, params)
    if name == 'estimator':
        return ['-r', f'odom:={args.robot_odom}']
    if name == 'simulator':  # the twin
        return ['-r', '__node:=twin', '-r', 'odom:=twin/odom',
                '-r', 'joint_states:=twin/joint_states', '-r', 'markers:=twin/markers']
    return []


def _command_args(args, params: dict) -> list:
    if args.robot_commands:
        output = params['commands.output']
        if output in ('setpoints', 'forward_command'):
            return ['-p', 'commands.output:=forward_command', '-r',
                    f'commands:={args.robot_commands}']
        return ['-p', f'commands.output:={output}', '-r',
                f'joint_trajectory:={args.robot_commands}']
    return []


def check(args):
    """Refuse what cannot be combined, in one line."""
    if args.robot_commands and not args.robot_odom:
        raise schema.ParamError('--robot-commands needs --robot-odom')
    if args.robot_odom and args.fast:
        raise schema.ParamError('--robot-odom runs in real time: a robot cannot go --fast')


def wait_for_robot(args, watcher, timeout: float = 30.0) -> str:
    """
    Wait until the estimator reports the robot's odometry: '' or what is missing.

    The gait must not start before the estimator receives odometry (its best-effort
    reader is added when it sees the publisher), or the first boundary has no sample
    before it. The estimator's /diagnostics say so (`odometry_samples`), once a second.
    """
    import time
    from diagnostic_msgs.msg import DiagnosticArray
    if not args.robot_odom:
        return ''
    seen = []

    def on_diagnostics(msg):
        for status in msg.status:
            if status.name.startswith('/crawler/estimator'):
                values = {kv.key: kv.value for kv in status.values}
                seen.append(int(values.get('odometry_samples', '0') or 0))
    subscription = watcher.node.create_subscription(DiagnosticArray, '/diagnostics',
                                                    on_diagnostics, 10)
    try:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            watcher.spin(0.1)
            if seen and seen[-1] >= 10:
                return ''
    finally:
        watcher.node.destroy_subscription(subscription)
    return (f'the estimator received no odometry on {args.robot_odom} in {timeout:.0f} s'
            if not seen or not seen[-1] else
            f'the estimator received too little odometry on {args.robot_odom}')


def odom_topic(args) -> str:
    return args.robot_odom or '/crawler/odom'


class TwinWatch:
    """Collects the estimator's crawler/twin and crawler/summary statuses."""

    def __init__(self, watcher):
        from crawler_ros.nodes.common import PROGRESS_QOS
        from diagnostic_msgs.msg import DiagnosticArray
        self.twin, self.samples, self.summary = {}, {}, {}
        for topic in ('/crawler/summary', '/crawler/twin/progress'):
            watcher.node.create_subscription(DiagnosticArray, topic, self._on, PROGRESS_QOS)

    def _on(self, msg):
        for status in msg.status:
            values = {kv.key: kv.value for kv in status.values}
            if status.name == 'crawler/twin' and 'twin_cycle' in values:
                self.twin[int(values['twin_cycle'])] = float(values['twin_rms'])
                self.samples[int(values['twin_cycle'])] = int(values.get('twin_samples', 0))
            elif status.name == 'crawler/summary':
                self.summary = values

    def settle(self, watcher, seconds: float = 5.0):
        """Take the last cycles' twin and summary statuses (they follow the progress)."""
        import time
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline and not (
                self.twin and set(watcher.rows) <= set(self.twin)):
            watcher.spin(0.05)

    def document(self) -> dict:
        """Return the keys `--json` adds: twin RMS per cycle, the running summary."""
        return {'twin': [{'cycle': c, 'rms': v, 'samples': self.samples.get(c, 0)}
                         for c, v in sorted(self.twin.items())],
                'summary': self.summary}

    def lines(self) -> list:
        out = []
        if self.twin:
            out.append('twin: RMS deviation of the measured trajectory from the twin [m]: '
                       + ', '.join(f'cycle {c} {v:.3g}' for c, v in sorted(self.twin.items())))
        if self.summary:
            s = self.summary
            out.append(f'summary: {s.get("n")} cycle(s), mean {float(s["mean"]):.6g} m, std '
                       f'{float(s["std"]):.3g} m, standard error '
                       f'{float(s["standard_error"]):.3g} m, predicted '
                       f'{float(s["predicted"]):.6g} m: '
                       + ('agrees' if s.get('agrees') == 'True' else 'does NOT agree'))
        return out
