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
TOPIC) and, per cycle, the RMS deviation from the twin. The remaps and overrides are the
system's (system.robot_links); run.py calls these helpers.
"""


def add_arguments(run):
    run.add_argument('--robot-odom', metavar='TOPIC',
                     help="a real robot's odometry (nav_msgs/Odometry, any QoS): the "
                     'estimator reads it, the simulator runs beside it as the twin')
    run.add_argument('--robot-commands', metavar='TOPIC',
                     help='with --robot-odom: also send the stroke as ros2_control commands '
                     'on TOPIC (commands.output: forward_command unless joint_trajectory)')


def wait_for_robot(args, listener, timeout: float = 30.0, recording: bool = False) -> str:
    """
    Wait until the estimator reports the robot's odometry: '' or what is missing.

    The gait must not start before the estimator receives odometry (its best-effort
    reader is added when it sees the publisher), or the first boundary has no sample
    before it. The estimator's /diagnostics say so (`odometry_samples`), once a second.
    """
    import time
    from crawler_ros import system
    if not args.robot_odom:
        return ''
    listener.watch_diagnostics()
    name = f'{system.namespace(args.namespace)}/estimator: progress'
    deadline = time.monotonic() + timeout
    samples = 0
    while time.monotonic() < deadline:
        listener.spin(0.1)
        counts = [int(values.get('odometry_samples') or 0)
                  for _, status, _, _, values in listener.statuses if status == name]
        samples = counts[-1] if counts else 0
        # the recorder too: it subscribes to the robot's topic when it appears
        readers = {i.node_name for i in
                   listener.node.get_subscriptions_info_by_topic(args.robot_odom)}
        if samples >= 10 and (not recording or 'recorder' in readers):
            settle = time.monotonic() + 0.5  # the recorder's match to complete
            while time.monotonic() < settle:
                listener.spin(0.1)
            return ''
    return (f'the estimator received {samples} odometry sample(s) on {args.robot_odom} '
            f'in {timeout:.0f} s')


class TwinWatch:
    """Collects the estimator's crawler/twin and crawler/summary statuses."""

    def __init__(self, listener, namespace: str):
        from crawler_ros.nodes.common import PROGRESS_QOS
        from diagnostic_msgs.msg import DiagnosticArray
        self.twin, self.samples, self.summary = {}, {}, {}
        for leaf in ('summary', 'twin/progress'):
            listener.node.create_subscription(DiagnosticArray, f'{namespace}/{leaf}', self._on,
                                              PROGRESS_QOS)

    def _on(self, msg):
        for status in msg.status:
            values = {kv.key: kv.value for kv in status.values}
            if status.name == 'crawler/twin' and 'twin_cycle' in values:
                self.twin[int(values['twin_cycle'])] = float(values['twin_rms'])
                self.samples[int(values['twin_cycle'])] = int(values.get('twin_samples', 0))
            elif status.name == 'crawler/summary':
                self.summary = values

    def settle(self, listener, rows: dict, seconds: float = 5.0):
        """Take the last cycles' twin and summary statuses (they follow the progress)."""
        import time
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline and not (self.twin and set(rows) <= set(self.twin)):
            listener.spin(0.05)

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
