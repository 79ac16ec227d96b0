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

"""In-process node tests: a private Context, an executor, injected parameters."""

import json
import math

from crawler_ros.core import params as schema
from crawler_ros.core.schedule import NS, run_cycles, Schedule
from crawler_ros.nodes.estimator import Estimator
from crawler_ros.nodes.gait_generator import GaitGenerator
from crawler_ros.nodes.qos import PROGRESS_QOS
from crawler_ros.nodes.simulator import Simulator
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
import pytest
import rclpy
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.time import Time
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger

RELIABLE = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def overrides(**values):
    return [Parameter(name.replace('__', '.'), value=value) for name, value in values.items()]


def setpoint(stamp_ns, lengths):
    msg = JointState()
    msg.header.stamp = Time(nanoseconds=stamp_ns).to_msg()
    msg.name = [f'segment_{i}' for i in range(len(lengths))]
    msg.position = [float(v) for v in lengths]
    return msg


def probe(context, add, name='probe'):
    node = add(rclpy.create_node(name, context=context))
    inbox = {'odom': [], 'diagnostics': [], 'progress': [], 'gait': [], 'setpoints': []}
    node.create_subscription(Odometry, '/crawler/odom', inbox['odom'].append, RELIABLE)
    node.create_subscription(DiagnosticArray, '/diagnostics', inbox['diagnostics'].append, 10)
    # deep: a fast-mode run may report many cycles between two spins of this probe
    node.create_subscription(DiagnosticArray, '/crawler/progress', inbox['progress'].append,
                             PROGRESS_QOS)
    node.create_subscription(String, '/crawler/gait', inbox['gait'].append, LATCHED)
    node.create_subscription(JointState, '/crawler/setpoints', inbox['setpoints'].append,
                             RELIABLE)
    return node, inbox


def test_simulator_integrates_and_drops_malformed_setpoints(ros):
    context, add, spin_until = ros
    sim = add(Simulator(context=context))
    node, inbox = probe(context, add)
    pub = node.create_publisher(JointState, '/crawler/setpoints', RELIABLE)  # volatile
    # the probe's reader and the simulator's volatile one (added on seeing our offer)
    assert spin_until(lambda: pub.get_subscription_count() >= 2)
    schedule = Schedule.of(schema.build_stroke(schema.DEFAULTS), 20.0)
    expected = run_cycles(schedule, schema.build_friction(schema.DEFAULTS), 1)
    bad = [setpoint(1, [1.0, 1.0]), setpoint(2, [math.nan]), setpoint(3, [-0.5]),
           setpoint(4, [math.inf])]
    for k in range(schedule.samples + 1):
        pub.publish(setpoint(schedule.stamp_ns(k), schedule.sample(k)[0]))
        if k == 3:
            for msg in bad:
                pub.publish(msg)
            pub.publish(setpoint(schedule.stamp_ns(2), schedule.sample(2)[0]))  # repeated
    assert spin_until(lambda: len(inbox['odom']) == schedule.samples + 1)
    xs = [m.pose.pose.position.x for m in inbox['odom']]
    assert all(math.isfinite(x) for x in xs)
    assert xs == list(expected)  # bit for bit the core's result
    assert sim.counts == dict(sim.counts, size=1, nonfinite=2, nonpositive=1, out_of_order=1)

    def reported():
        return any(s.level == b'\x01' and {kv.key: kv.value for kv in s.values}.get('dropped')
                   == '5' for m in inbox['diagnostics'] for s in m.status)
    assert spin_until(reported, timeout=3.0)


def test_simulator_takes_a_burst_and_reports_a_jump(ros):
    context, add, spin_until = ros
    sim = add(Simulator(context=context))
    node, inbox = probe(context, add)
    pub = node.create_publisher(JointState, '/crawler/setpoints', RELIABLE)
    assert spin_until(lambda: pub.get_subscription_count() >= 2)
    burst = 3000  # all at once, far above any rate: none may be lost
    for k in range(burst):
        pub.publish(setpoint(k * 1000, [1.0 + 0.05 * (k % 2)]))
    pub.publish(setpoint(burst * 1000, [2.5]))  # a 138 % step
    # a wait, not a claim (the count is): 3001 messages through one in-process executor
    # took over 30 s at a load of 10-12 on 2 cores
    assert spin_until(lambda: len(inbox['odom']) == burst + 1, timeout=120.0)
    assert sim.counts['integrated'] == burst + 1 and sim.counts['jumps'] == 1
    assert all(math.isfinite(m.pose.pose.position.x) for m in inbox['odom'])
    assert 'changed by 138%' in sim.last_reason


def test_simulator_rejects_bad_friction_and_keeps_the_old_value(ros):
    context, add, _ = ros
    sim = add(Simulator(context=context))
    for name, value, words in (('friction.tau_minus', -1.0, 'tau_minus'),
                               ('friction.tau_plus', math.nan, 'tau_plus'),
                               ('friction.mu_plus', 2, 'type')):
        result = sim.set_parameters([Parameter(name, value=value)])[0]
        assert not result.successful and words in result.reason, result.reason
    zero = sim.set_parameters_atomically([Parameter(f'friction.{k}', value=0.0) for k in
                                          ('tau_minus', 'tau_plus', 'mu_minus', 'mu_plus')])
    assert not zero.successful and 'all zero' in zero.reason
    assert sim.get_parameter('friction.tau_minus').value == 3.0
    assert sim.friction.tau_minus == 3.0
    assert sim.set_parameters([Parameter('friction.tau_plus', value=2.0)])[0].successful
    assert sim.friction.tau_plus == 2.0


def test_simulator_reset_puts_the_body_back(ros):
    context, add, spin_until = ros
    sim = add(Simulator(context=context))
    node, inbox = probe(context, add)
    pub = node.create_publisher(JointState, '/crawler/setpoints', RELIABLE)
    client = node.create_client(Trigger, '/crawler/simulator/reset')
    assert spin_until(lambda: pub.get_subscription_count() >= 2 and client.service_is_ready())
    pub.publish(setpoint(0, [1.0]))
    pub.publish(setpoint(NS // 2, [1.1]))
    assert spin_until(lambda: len(inbox['odom']) == 2)
    assert inbox['odom'][-1].pose.pose.position.x < 0.0  # elongation moves x1 back
    future = client.call_async(Trigger.Request())
    assert spin_until(future.done) and future.result().success
    assert sim.x1 == 0.0 and sim.lengths is None


def test_gait_generator_rejects_inconsistent_gaits(ros):
    context, add, _ = ros
    gen = add(GaitGenerator(context=context, parameter_overrides=overrides(
        gait__type='square_wave')))
    for name, value, words in (('gait.wave_width', 1.5, 'delta'),
                               ('gait.wave_epsilon', -1.0, 'wave_epsilon'),
                               ('gait.type', 'hopping', 'gait.type'),
                               ('gait.rate', 0.0, 'gait.rate'),
                               ('gait.period', 1, 'type')):
        result = gen.set_parameters([Parameter(name, value=value)])[0]
        assert not result.successful and words in result.reason, result.reason
    assert gen.get_parameter('gait.wave_width').value == 0.25
    with pytest.raises(SystemExit, match='constant_length needs body.segments = 2'):
        GaitGenerator(context=context, parameter_overrides=overrides(
            gait__type='constant_length'))


def test_fast_mode_pipeline_and_change_at_cycle_boundary(ros):
    context, add, spin_until = ros
    # more cycles than the generator's fast-mode window holds, so the change lands mid-run
    fast = overrides(sim__fast=True, gait__cycles=100, gait__rate=50.0)
    add(Simulator(context=context, parameter_overrides=fast))
    add(Estimator(context=context))
    node, inbox = probe(context, add)
    gen = add(GaitGenerator(context=context, parameter_overrides=fast))
    # waits, not claims (the counts are): the first cycle took over 10 s at a load of 13
    assert spin_until(lambda: len(inbox['progress']) >= 1, timeout=60.0)
    assert gen.set_parameters([Parameter('gait.amplitude', value=0.2)])[0].successful
    # 100 cycles of 50 setpoints, some 20 000 callbacks on one in-process executor, took
    # over 60 s at a load of 8-12 on 2 cores
    assert spin_until(lambda: len(inbox['progress']) >= 100, timeout=240.0)
    rows = [{kv.key: kv.value for kv in m.status[0].values} for m in inbox['progress']]
    assert [int(r['cycle']) for r in rows] == list(range(1, 101))
    announced = [json.loads(m.data) for m in inbox['gait']]
    assert [g['epoch'] for g in announced] == [0, 1]
    switch = announced[1]['first_cycle']  # cycles done when the new stroke starts
    assert 1 <= switch < 100
    measured = [float(r['measured']) for r in rows]
    # (3.15) with alpha = 0.75: 0.5 |delta|, before and after the change at the boundary,
    # exact (docs/interfaces.md: 1e-12; x1 <= 10 m rounds a cycle by 4e-14 at most)
    assert measured[:switch] == pytest.approx([0.05] * switch, rel=1e-12, abs=0.0)
    assert measured[switch:] == pytest.approx([0.10] * (100 - switch), rel=1e-12, abs=0.0)
    assert all(r['equation'] == '(3.15)' for r in rows)
    # every setpoint, the closing one too (this probe takes one per spin: let it catch up)
    assert spin_until(lambda: len(inbox['setpoints']) >= 100 * 50 + 1, timeout=240.0)
    assert len(inbox['setpoints']) == 100 * 50 + 1


def test_estimator_identifies_alpha_from_a_dry_breather(ros):
    context, add, spin_until = ros
    add(Estimator(context=context, parameter_overrides=overrides(
        friction__tau_minus=4.0, friction__tau_plus=1.0)))
    node, inbox = probe(context, add)
    gait_pub = node.create_publisher(String, '/crawler/gait', LATCHED)
    odom_pub = node.create_publisher(Odometry, '/crawler/odom', RELIABLE)  # volatile
    # the probe's reader and the estimator's volatile one (it adds it on seeing our offer)
    assert spin_until(lambda: odom_pub.get_subscription_count() >= 2)
    params = dict(schema.DEFAULTS, **{'gait.amplitude': 0.2})
    schedule = Schedule.of(schema.build_stroke(params), params['gait.rate'])
    # a measured cycle of 0.1 m with delta 0.2 m means alpha = 0.75 (3.15), not 0.8
    for stamp, x in ((0, 0.0), (schedule.period_ns, 0.1)):
        msg = Odometry()
        msg.header.stamp = Time(nanoseconds=stamp).to_msg()
        msg.pose.pose.position.x = x
        odom_pub.publish(msg)
    gait = {'params': {k: v for k, v in params.items() if k.split('.')[0] in ('gait', 'body')},
            'start_ns': 0, 'first_cycle': 0, 'epoch': 0, 'schedule': schedule.describe()}
    gait_pub.publish(String(data=json.dumps(gait)))
    assert spin_until(lambda: inbox['progress'])
    status = inbox['progress'][0].status[0]
    values = {kv.key: kv.value for kv in status.values}
    # (3.15) inverted and the closed form: exact but for rounding (values are repr'd)
    assert float(values['identified_alpha']) == pytest.approx(0.75, rel=1e-12, abs=0.0)
    assert float(values['configured_alpha']) == pytest.approx(0.8, rel=1e-12, abs=0.0)
    assert status.level == b'\x01'  # 0.1 against 0.12 predicted: a WARN
    assert float(values['predicted']) == pytest.approx(0.6 * 0.2, rel=1e-12, abs=0.0)
