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
designer: the live loop, designing for the substrate identified and switching the gait.

It listens to /crawler/identified (the estimator's law) and /crawler/gait (the stroke
running). For a fitted law narrow enough (the first, then one fitted on twice the cycles
of the last design: adapt.due) it asks crawler_ros.design.adapt whether a design for it
(robust over its intervals) gains enough over the running stroke, in a worker thread (a
design takes seconds of CPU); if so it sends the design's gait.* to the gait generator in one
set_parameters_atomically call (which checks it again: a refused one changes nothing).
Each decision is logged, published on ~/status (recorded) and said on /diagnostics.
"""

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Optional

from crawler_ros.core import hardware
from crawler_ros.core import params as schema
from crawler_ros.core.contract import (ContractError, GaitDescription, IdentifiedLaw,
                                       status_pairs)
from crawler_ros.core.schedule import Schedule
from crawler_ros.design import adapt
from crawler_ros.design.command import problem
from crawler_ros.nodes.diagnostics import diagnostic_array, Health, OK, status, WARN
from crawler_ros.nodes.gait_topic import received_gait
from crawler_ros.nodes.parameters import ParameterMixin
from crawler_ros.nodes.qos import LATCHED_QOS, PROGRESS_QOS
from crawler_ros.nodes.spin import GracefulNode, spin_node
from crawler_ros.nodes.timers import steady_timer
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from std_msgs.msg import String

STATUS = 'crawler/designer'


@dataclass(frozen=True)
class DesignerSettings:
    """The designer's parameters (designer.*) and the body and limits it designs for."""

    objective: str
    min_gain: float
    max_width: float
    robust: bool
    family: Optional[str]
    restarts: int
    params: dict

    @classmethod
    def of(cls, params: dict) -> 'DesignerSettings':
        """Read the settings from the parameters."""
        return cls(params['designer.objective'], params['designer.min_gain'],
                   params['designer.max_width'], params['designer.robust'],
                   params['designer.family'] or None, params['designer.restarts'],
                   dict(params))


class Designer(ParameterMixin, GracefulNode, Node):
    """Designs for the identified law and hands a better stroke to the gait generator."""

    Settings = DesignerSettings

    def __init__(self, **kwargs):
        super().__init__('designer', namespace=kwargs.pop('namespace', 'crawler'), **kwargs)
        self.declare_crawler_parameters(('body', 'commands', 'designer'))
        self.status_pub = self.create_publisher(DiagnosticArray, '~/status', PROGRESS_QOS)
        self.health = Health(self, 'designer')
        self.gait = None
        self.law = None
        self.designed_for = 0        # the cycle count of the last law designed for
        self.seen = None             # ... and of the last law looked at
        self.work = ThreadPoolExecutor(max_workers=1)
        self.future = None
        self.sending = None
        self.switches = 0
        self.last = 'waiting for an identified law'
        self.level = OK
        self.client = AsyncParameterClient(self, 'gait_generator')
        self.create_subscription(DiagnosticArray, 'identified', self._on_identified,
                                 PROGRESS_QOS)
        self.create_subscription(String, 'gait', self._on_gait, LATCHED_QOS)
        steady_timer(self, 0.2, self._step)
        steady_timer(self, 1.0, self._publish_health)

    def _on_gait(self, msg: String):
        gait = received_gait(self, msg)
        if gait is not None:
            self.gait = gait

    def _on_identified(self, msg: DiagnosticArray):
        for entry in msg.status:
            if entry.name != IdentifiedLaw.STATUS:
                continue
            try:
                self.law = IdentifiedLaw.from_pairs(status_pairs(entry), entry.message)
            except ContractError as error:
                self.get_logger().warn(f'ignoring malformed /crawler/identified: {error}')

    def _step(self):
        """Start a design for a new law; act on one that finished."""
        if self.future is not None and self.future.done():
            future, self.future = self.future, None
            self._decided(future)
        law = self.law
        if (self.future is not None or self.sending is not None or law is None
                or self.gait is None or law.cycles == self.seen):
            return
        self.seen = law.cycles
        why = adapt.unready(law, self.settings.max_width)
        if why:
            self._say(OK, f'no switch: {why}', {'cycles': law.cycles})
        elif adapt.due(law.cycles, self.designed_for):
            self.designed_for = law.cycles
            self.future = self.work.submit(self._consider, law, self.gait)

    def _consider(self, law: IdentifiedLaw, gait: GaitDescription):
        s = self.settings
        body, limits = problem(dict(s.params, **{'gait.rate': gait.rate}))
        return adapt.consider(law, gait.params, body, limits, s.objective, s.min_gain,
                              s.max_width, s.robust, s.family, s.restarts)

    def _decided(self, future):
        try:
            proposal = future.result()
        except (ArithmeticError, RuntimeError, ValueError) as error:    # ParamError too
            self._say(WARN, f'no design: {error}', {})
            return
        values = {'switch': proposal.switch, 'gain': proposal.gain, 'running': proposal.running,
                  'value': proposal.value, 'cycles': self.designed_for,
                  'family': proposal.design.family if proposal.design else ''}
        if not proposal.switch:
            self._say(OK, f'no switch: {proposal.reason}', values)
            return
        gait = dict(proposal.gait, **{'gait.cycles': self.gait.cycles})
        try:
            # never past a limit (the gait generator checks it again, max_force too)
            params = schema.resolve(dict(self.gait.params, **gait))
            hardware.check_limits(Schedule.of(schema.build_stroke(params), params['gait.rate']),
                                  self.settings.params)
        except (schema.ParamError, ValueError) as error:
            self._say(WARN, f'no switch: the design is refused here: {error}', values)
            return
        if not self.client.services_are_ready():
            self._say(WARN, 'no switch: the gait generator does not answer', values)
            return
        self.sending = self.client.set_parameters_atomically(
            [Parameter(k, value=v) for k, v in gait.items()])
        self.sending.add_done_callback(lambda f, v=values, r=proposal.reason:
                                       self._sent(f, v, r))

    def _sent(self, future, values: dict, reason: str):
        self.sending = None
        result = future.result()
        answer = result.result if result is not None else None
        if answer is None or not answer.successful:
            why = answer.reason if answer is not None else 'no answer'
            self._say(WARN, f'switch refused by the gait generator: {why}', values)
            return
        self.switches += 1
        self._say(OK, f'switched: {reason}', dict(values, switches=self.switches))

    def _say(self, level: bytes, message: str, values: dict):
        self.last, self.level = message, level
        (self.get_logger().info if level == OK else self.get_logger().warn)(message)
        pairs = {k: v for k, v in values.items() if v is not None}
        self.status_pub.publish(diagnostic_array(self.get_clock().now().to_msg(), [
            status(STATUS, level, message, dict(pairs, switches=self.switches))]))

    def _publish_health(self):
        self.health.publish(self.level, self.last, {'switches': self.switches,
                                                    'designing': self.future is not None})

    def destroy_node(self) -> bool:
        """Stop the worker (a design under way is not waited for) and the node."""
        self.work.shutdown(wait=False, cancel_futures=True)
        return super().destroy_node()


def main(args: Optional[list] = None) -> int:
    """Run the designer node; return the exit code."""
    return spin_node(Designer, args=args)


if __name__ == '__main__':
    raise SystemExit(main())
