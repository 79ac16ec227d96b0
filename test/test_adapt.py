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

"""The live loop: when to switch (design.adapt), and the designer on the emulated robot."""

import signal
import subprocess

from crawler_ros.core import hardware
from crawler_ros.core import params as schema
from crawler_ros.core.contract import Coefficient, GaitDescription, IdentifiedLaw
from crawler_ros.core.friction import Friction
from crawler_ros.core.schedule import NS
from crawler_ros.design import adapt, Body, design, LawSet, Limits
from messages import setpoint_path
import numpy as np
import pytest

BODY = Body(1, 1.0, 100.0)
LIMITS = Limits(0.8, 1.2, 0.4)
BREATHER = {'gait.type': 'breathing', 'gait.amplitude': 0.1, 'gait.period': 1.0}


def dry(tau_minus: float, width: float, cycles: int = 3) -> IdentifiedLaw:
    """Return a normalised dry law as the estimator identifies it: tau_plus = 1 - tau_minus."""
    half = width / 2.0
    return IdentifiedLaw('dry', cycles, {
        'tau_minus': Coefficient(tau_minus, tau_minus - half, tau_minus + half),
        'tau_plus': Coefficient(1.0 - tau_minus, 1.0 - tau_minus - half,
                                1.0 - tau_minus + half)}, residual_rms=1e-5)


def closed_form_speed(tau_minus: float, tau_plus: float, max_rate: float) -> float:
    """
    Return the fastest mean speed of a dry one-segment crawler within max_rate.

    Elongating at rate r the part at rest splits l so that tau_plus a = tau_minus b: the
    rear end moves back at r tau_plus / (tau_minus + tau_plus); contracting, forward at
    r tau_minus / (tau_minus + tau_plus). Over a loop of amplitude A run at r both ways
    (period 2 A / r) the rear end gains A (tau_minus - tau_plus) / (tau_minus + tau_plus):
    the speed r (tau_minus - tau_plus) / (2 (tau_minus + tau_plus)), at most at r = max_rate
    whatever A (rate independence, section 3.1).
    """
    return max_rate * (tau_minus - tau_plus) / (2.0 * (tau_minus + tau_plus))


def test_no_switch_until_the_law_is_narrow_enough():
    proposal = adapt.consider(dry(2.0 / 3.0, 0.5), BREATHER, BODY, LIMITS, max_width=0.2)
    assert not proposal.switch and 'not narrow enough' in proposal.reason
    assert 'tau_minus interval 0.5 wide' in proposal.reason and proposal.design is None
    unfitted = IdentifiedLaw('dry', 0, reason='too few cycles')
    proposal = adapt.consider(unfitted, BREATHER, BODY, LIMITS)
    assert not proposal.switch and 'too few cycles' in proposal.reason


def test_the_gain_is_the_design_against_the_running_stroke():
    proposal = adapt.consider(dry(2.0 / 3.0, 0.01), BREATHER, BODY, LIMITS, robust=False,
                              family='loop')
    # the breather (3.15): |delta| (tau_minus - tau_plus) / (tau_minus + tau_plus) a cycle
    assert proposal.running == pytest.approx(0.1 / 3.0, rel=1e-9)
    best = closed_form_speed(2.0 / 3.0, 1.0 / 3.0, 0.4)
    assert proposal.value == pytest.approx(best, rel=1e-3)
    assert proposal.gain == pytest.approx(best / (0.1 / 3.0) - 1.0, rel=1e-3)
    assert proposal.switch and proposal.gait['gait.type'] == 'loop'
    # the same design running: nothing to gain
    again = adapt.consider(dry(2.0 / 3.0, 0.01), proposal.gait, BODY, LIMITS, robust=False,
                           family='loop')
    assert not again.switch and 'below designer.min_gain' in again.reason
    assert abs(again.gain) < 1e-3


def test_law_set_takes_the_free_coefficients_intervals():
    law = adapt.law_set(dry(0.7, 0.1))
    assert law.nominal.tau_minus == 0.7 and law.model == 'dry'
    assert law.intervals['tau_minus'] == pytest.approx((0.65, 0.75))
    with pytest.raises(schema.ParamError, match='no fitted law'):
        adapt.law_set(IdentifiedLaw('dry', 0, reason='none'))


def test_the_designer_switches_the_emulated_robot_to_the_design_for_its_substrate(
        ros, listening, tmp_path):
    """
    Real time: the robot's substrate (tau_minus 2, tau_plus 1) is not the configured one.

    The robot starts on the configured breather, the estimator identifies a dry law from
    its cycles, the designer designs for it and switches; the designed stroke's measured
    speed is within 5 % of what `crawler design` gives for the robot's true law, and of its
    closed form. Every setpoint sent stays within the limits; the bag holds both epochs and
    the transition, and replays across them.
    """
    from crawler_ros.harness import executable
    from crawler_ros.nodes.emulator import Emulator
    from crawler_ros.nodes.estimator import Estimator
    from crawler_ros.nodes.recorder import Recorder
    context, add, spin_until = ros
    bag = tmp_path / 'bag'
    limits = overrides({'commands.min_length': 0.8, 'commands.max_length': 1.2,
                        'commands.max_rate': 0.4})
    recorder = add(Recorder(context=context, parameter_overrides=overrides(
        {'recorder.output': str(bag), 'recorder.topics': '/robot/odom'})))
    remap = ['--ros-args', '-r', 'odom:=/robot/odom']
    estimator = add(Estimator(context=context, cli_args=remap))
    add(Emulator(context=context, cli_args=remap, parameter_overrides=limits + overrides(
        {'emulator.tau_minus': 2.0, 'emulator.tau_plus': 1.0})))
    # its own process, as `crawler run --adapt` starts it: a design's seconds of CPU do not
    # hold up the robot's nodes here (one interpreter lock)
    log = open(tmp_path / 'designer.log', 'w')
    designer = subprocess.Popen(
        [executable('designer'), '--ros-args', '-r', '__ns:=/crawler', '-p',
         'commands.min_length:=0.8', '-p', 'commands.max_length:=1.2', '-p',
         'commands.max_rate:=0.4'], stdout=log, stderr=subprocess.STDOUT)
    try:
        _adapt(context, add, spin_until, listening, recorder, estimator, limits, bag)
    finally:
        designer.send_signal(signal.SIGINT)
        try:
            designer.wait(timeout=20.0)
        except subprocess.TimeoutExpired:
            designer.kill()
            designer.wait()
        log.close()
        print((tmp_path / 'designer.log').read_text())


def _adapt(context, add, spin_until, listening, recorder, estimator, limits, bag):
    from crawler_ros.bag.info import bag_info
    from crawler_ros.bag.reader import read_messages
    from crawler_ros.bag.reestimate import reestimate
    from crawler_ros.nodes.gait_generator import GaitGenerator
    from std_srvs.srv import SetBool
    with listening(context) as inbox:
        assert spin_until(lambda: estimator.best_effort is not None
                          and len(estimator.measured) > 10)
        assert spin_until(lambda: '/robot/odom' in recorder.recording)
        gen = add(GaitGenerator(context=context, parameter_overrides=limits + overrides(
            {'gait.rate': 100.0, 'gait.wait_readers': 2})))

        def designed():
            gaits = [GaitDescription.from_json(m.data) for m in inbox['gait']]
            return [g for g in gaits if g.kind != 'breathing']
        assert spin_until(lambda: designed(), timeout=60.0)
        new = designed()[-1]
        wanted = new.first_cycle + 10
        assert spin_until(lambda: len(inbox['progress']) >= wanted, timeout=60.0)
        caller = add(rclpy_node(context, 'caller'))
        pause = caller.create_client(SetBool, '/crawler/gait_generator/pause')
        assert pause.wait_for_service(timeout_sec=5.0)
        future = pause.call_async(SetBool.Request(data=True))
        assert spin_until(future.done) and future.result().success
        assert spin_until(lambda: gen.held_ns is not None, timeout=10.0)
        assert spin_until(lambda: recorder.writer.counts.get('/crawler/progress', 0)
                          >= len(inbox['progress']), timeout=10.0)
        spin_until(lambda: False, timeout=0.5)
        recorder.close()
    rows = [{kv.key: kv.value for kv in m.status[0].values} for m in inbox['progress']]
    cycles = {int(r['cycle']): float(r['measured']) for r in rows}
    before = [cycles[c] for c in range(1, new.first_cycle + 1) if c in cycles]
    after = [cycles[c] for c in range(new.first_cycle + 1, wanted + 1) if c in cycles]
    period = new.period_ns / NS
    measured_before, measured_after = np.mean(before), np.sum(after) / (len(after) * period)
    truth = design(BODY, LawSet(Friction(2.0, 1.0, 0.0, 0.0)), LIMITS, 'speed', restarts=1)
    print('breather', measured_before, 'm/s; designed', measured_after, 'm/s; crawler design',
          truth.predicted['speed'], 'm/s;', new.kind, new.params.get('gait.vertices'))
    # the breather: (3.15) on the robot's law, 0.1 / 3 m a 1 s cycle
    assert measured_before == pytest.approx(0.1 / 3.0, rel=0.05)
    assert truth.predicted['speed'] == pytest.approx(closed_form_speed(2.0, 1.0, 0.4), rel=1e-3)
    assert measured_after == pytest.approx(truth.predicted['speed'], rel=0.05)
    # the bag: complete, both epochs and the transition, every setpoint within the limits
    assert bag_info(bag)['complete']
    setpoints = [m for _, _, _, m in read_messages(bag, ['/crawler/setpoints'])]
    stamps, lengths = setpoint_path(setpoints)
    assert len(setpoints) == gen.published
    assert lengths.min() >= 0.8 and lengths.max() <= 1.2
    assert hardware.path_rate(stamps, lengths) <= 0.4
    kinds = [GaitDescription.from_json(m.data).kind
             for _, _, _, m in read_messages(bag, ['/crawler/gait'])]
    assert kinds[0] == 'breathing' and kinds[-1] == new.kind
    statuses = [s for _, _, _, m in read_messages(bag, ['/crawler/designer/status'])
                for s in m.status]
    assert [s.message.split(':')[0] for s in statuses].count('switched') == 1
    outcome = reestimate(bag, '/robot/odom')
    assert outcome.identical, outcome.differences
    assert set(outcome.replayed) >= set(range(1, wanted + 1))


def overrides(values: dict) -> list:
    from rclpy.parameter import Parameter
    return [Parameter(name, value=value) for name, value in values.items()]


def rclpy_node(context, name: str):
    import rclpy
    return rclpy.create_node(name, context=context)
