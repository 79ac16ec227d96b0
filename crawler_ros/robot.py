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
system's (system.robot_links); run.py calls these helpers, verbs/run.py has the options.
"""

from typing import TYPE_CHECKING

from crawler_ros.core.contract import ContractError, RunningSummary, status_pairs, TwinCycle

if TYPE_CHECKING:  # the harness imports this module's users
    from crawler_ros.harness import Listener


# [s] at most for the robot's odometry publisher to be matched, then the run is refused
MATCH_TIMEOUT = 30.0
# Printed before a run with a robot: its first cycle may have no sample before it.
UNJUDGED_FIRST = ('the robot may send no odometry at rest: its first cycle may go unjudged; '
                  'cycles are judged from the first boundary its odometry brackets')


def wait_for_robot(robot_odom: str, namespace: str, listener: 'Listener',
                   timeout: float = 30.0, recording: bool = False) -> str:
    """
    Wait until the robot's odometry publisher is matched to the estimator (and recorder).

    The gait must not start before the estimator's reader is matched to the robot's
    publisher (its best-effort reader is added when it sees one), or its first samples are
    lost. A robot may send nothing at rest: matched is enough, samples are not waited for.
    The estimator's /diagnostics say so (`odometry_publishers`), the recorder's too
    (`matched_topics`), once a second.

    Args:
        robot_odom: the robot's odometry topic ('' without a robot: nothing to wait for).
        namespace: the crawler's namespace (absolute).
        listener: the harness's Listener.
        timeout: how long to wait [s].
        recording: the recorder must read the robot's topic too.

    Returns:
        '' once matched, else one line: what is not.
    """
    import time
    if not robot_odom:
        return ''
    listener.watch_diagnostics()
    deadline = time.monotonic() + timeout
    publishers, recorded = 0, not recording
    while time.monotonic() < deadline:
        listener.spin(0.1)
        estimator = _latest(listener, f'{namespace}/estimator: progress')
        publishers = int(estimator.get('odometry_publishers') or 0)
        if recording:
            recorder = _latest(listener, f'{namespace}/recorder: bag')
            recorded = robot_odom in recorder.get('matched_topics', '').split()
        if publishers and recorded:
            return ''
    if not publishers:
        return f'no publisher of {robot_odom} matched the estimator in {timeout:.0f} s'
    return f'the recorder did not match the publisher of {robot_odom} in {timeout:.0f} s'


def _latest(listener: 'Listener', name: str) -> dict:
    """Return the values of the latest status `name` on /diagnostics ({} if none yet)."""
    found = [values for _, status, _, _, values in listener.statuses if status == name]
    return found[-1] if found else {}


class TwinWatch:
    """Collects the estimator's crawler/twin and crawler/summary statuses, as records."""

    def __init__(self, listener: 'Listener', namespace: str):
        """Subscribe to `namespace`'s summary and twin/progress in `listener`."""
        from crawler_ros.nodes.qos import PROGRESS_QOS
        from diagnostic_msgs.msg import DiagnosticArray
        self.twin = {}        # cycle -> TwinCycle
        self.summary = None   # the latest RunningSummary
        self.malformed = 0
        for leaf in ('summary', 'twin/progress'):
            listener.node.create_subscription(DiagnosticArray, f'{namespace}/{leaf}', self._on,
                                              PROGRESS_QOS)

    def _on(self, msg):
        for status in msg.status:
            try:
                if status.name == TwinCycle.STATUS:
                    twin = TwinCycle.from_pairs(status_pairs(status))
                    self.twin[twin.cycle] = twin
                elif status.name == RunningSummary.STATUS:
                    self.summary = RunningSummary.from_pairs(status_pairs(status))
            except ContractError:
                self.malformed += 1

    def settle(self, listener: 'Listener', rows: dict, seconds: float = 5.0) -> None:
        """Take the last cycles' twin and summary statuses (they follow the progress)."""
        import time
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline and not (self.twin and set(rows) <= set(self.twin)):
            listener.spin(0.05)

    def document(self) -> dict:
        """Return the keys `--json` adds: twin RMS per cycle, the summary's values (strings)."""
        return {'twin': [t.to_dict() for _, t in sorted(self.twin.items())],
                'summary': dict(self.summary.to_pairs()) if self.summary else {}}

    def lines(self) -> list:
        """Return the lines the table adds: the twin's deviation per cycle, the summary."""
        out = []
        if self.twin:
            out.append('twin: RMS deviation of the measured trajectory from the twin [m]: '
                       + ', '.join(f'cycle {c} {t.rms:.3g}' for c, t in sorted(self.twin.items())))
        if self.summary:
            s = self.summary
            out.append(f'summary: {s.n} cycle(s), mean {s.mean:.6g} m, std {s.std:.3g} m, '
                       f'standard error {s.standard_error:.3g} m, predicted '
                       f'{s.predicted:.6g} m: ' + ('agrees' if s.agrees else 'does NOT agree'))
        return out
