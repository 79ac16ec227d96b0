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

"""A real robot in the loop: the estimator on measured odometry (in-process nodes)."""

import json
import os
import time

from crawler_ros.core import params as schema
from crawler_ros.core.friction import Friction
from crawler_ros.core.schedule import NS, Schedule
from crawler_ros.core.sensor import measured_run, SensorModel
from crawler_ros.nodes import cdr
from crawler_ros.nodes.estimator import Estimator
from crawler_ros.nodes.qos import PROGRESS_QOS
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
import numpy as np
import pytest
import rclpy
from rclpy.parameter import Parameter
from rclpy.qos import (DurabilityPolicy, qos_profile_sensor_data, QoSProfile,
                       ReliabilityPolicy)
from rclpy.time import Time
from std_msgs.msg import String

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
LAW = Friction(3.0, 1.0)


def probe(context, add):
    node = add(rclpy.create_node('probe', context=context))
    inbox = {'progress': [], 'diagnostics': [], 'summary': [], 'identified': []}
    node.create_subscription(DiagnosticArray, '/crawler/progress', inbox['progress'].append,
                             PROGRESS_QOS)
    node.create_subscription(DiagnosticArray, '/crawler/summary', inbox['summary'].append,
                             PROGRESS_QOS)
    node.create_subscription(DiagnosticArray, '/crawler/identified',
                             inbox['identified'].append, PROGRESS_QOS)
    node.create_subscription(DiagnosticArray, '/diagnostics', inbox['diagnostics'].append, 10)
    return node, inbox


def gait_message(params, schedule, start_ns=0):
    return String(data=json.dumps({
        'params': {k: v for k, v in params.items() if k.split('.')[0] in ('gait', 'body')},
        'start_ns': start_ns, 'first_cycle': 0, 'epoch': 0, 'cycles': 0,
        'schedule': schedule.describe()}))


def odometry(stamp_ns, x):
    msg = Odometry()
    msg.header.stamp = Time(nanoseconds=int(stamp_ns)).to_msg()
    msg.header.frame_id, msg.child_frame_id = 'odom', 'base_link'
    msg.pose.pose.position.x = float(x)
    return msg


def test_best_effort_jittered_noisy_odometry_with_a_clock_offset_closes_each_cycle(ros):
    context, add, spin_until = ros
    offset = 1000.0  # the robot's clock is 1000 s behind the ROS graph's
    add(Estimator(context=context, parameter_overrides=[
        Parameter('estimator.clock_offset', value=offset)]))
    node, inbox = probe(context, add)
    params = dict(schema.DEFAULTS, **{'gait.rate': 50.0})
    schedule = Schedule.of(schema.build_stroke(params), params['gait.rate'])
    start = int(2000 * NS)
    node.create_publisher(String, '/crawler/gait', LATCHED).publish(
        gait_message(params, schedule, start))
    odom_pub = node.create_publisher(Odometry, '/crawler/odom', qos_profile_sensor_data)
    assert spin_until(lambda: odom_pub.get_subscription_count() >= 1)
    sensor = SensorModel(noise=1e-4)
    stamps, x = measured_run(schedule, LAW, 3, sensor, seed=3)
    for k, (stamp, value) in enumerate(zip(stamps, x)):
        odom_pub.publish(odometry(stamp + start - int(offset * NS), value))
        if k % 5 == 0:  # best effort: do not outrun the reader
            spin_until(lambda: False, timeout=0.005)
    assert spin_until(lambda: len(inbox['progress']) >= 3)
    rows = [{kv.key: kv.value for kv in m.status[0].values} for m in inbox['progress']]
    assert [int(r['cycle']) for r in rows] == [1, 2, 3]
    for row in rows:
        error, u = abs(float(row['measured']) - 0.05), float(row['uncertainty'])
        assert 0.0 < u < 5e-4 and error < 3.0 * u + 1e-4
        # the boundary stamps are whole ns (the schedule), written in seconds: rounding only
        assert float(row['t_start']) == pytest.approx(2000.0 + (int(row['cycle']) - 1),
                                                      rel=1e-12, abs=0.0)
    assert spin_until(lambda: len(inbox['summary']) >= 3)
    summary = {kv.key: kv.value for kv in inbox['summary'][-1].status[0].values}
    assert inbox['summary'][-1].status[0].name == 'crawler/summary'
    assert summary['n'] == '3' and summary['agrees'] == 'True'


def test_odometry_without_a_gait_is_a_warning_with_its_reason(ros):
    context, add, spin_until = ros
    add(Estimator(context=context))
    node, inbox = probe(context, add)
    odom_pub = node.create_publisher(Odometry, '/crawler/odom', qos_profile_sensor_data)
    assert spin_until(lambda: odom_pub.get_subscription_count() >= 1)
    deadline = time.monotonic() + 6.0

    def stuck():
        return any('no gait known' in s.message and s.level == b'\x01'
                   for m in inbox['diagnostics'] for s in m.status)
    k = 0
    while time.monotonic() < deadline and not stuck():
        odom_pub.publish(odometry(k * 20_000_000, 0.0))
        k += 1
        spin_until(lambda: False, timeout=0.02)
    assert stuck()
    assert not any(s.message == 'ok' for m in inbox['diagnostics'] for s in m.status
                   if 'estimator' in s.name)


def bag_stamps(recorder, topic: str) -> list:
    """Return a list that fills with the header stamps of `topic` as the recorder writes it."""
    stamps, write = [], recorder.writer.write

    def writing(name, timestamp_ns, data, received=None):
        write(name, timestamp_ns, data, received)
        if name == topic:
            stamps.append(cdr.odometry_stamp_x(data)[0])
    recorder.writer.write = writing
    return stamps


def robot_run(ros, emulated, cycles=2, bag=None):
    """Gait generator (real time), emulator and estimator on /robot/odom; the progress."""
    from crawler_ros.nodes.emulator import Emulator
    from crawler_ros.nodes.gait_generator import GaitGenerator
    from crawler_ros.nodes.recorder import Recorder
    context, add, spin_until = ros
    # the robot's odometry is outside the crawler's namespace: recorded as told
    recorder = bag and add(Recorder(context=context, parameter_overrides=[
        Parameter('recorder.output', value=str(bag)),
        Parameter('recorder.topics', value='/robot/odom')]))
    # a period of 1 s: a loaded machine slows the emulator's sensor; a boundary is judged
    # with samples up to T/4 apart
    gait = [Parameter('gait.period', value=1.0), Parameter('gait.rate', value=100.0),
            Parameter('gait.cycles', value=cycles)]
    remap = ['--ros-args', '-r', 'odom:=/robot/odom']
    # the robot's clock runs clock_offset ahead: the estimator takes it back
    estimator = add(Estimator(context=context, cli_args=remap, parameter_overrides=[
        Parameter('estimator.clock_offset', value=-emulated.get('clock_offset', 0.0))]))
    add(Emulator(context=context, cli_args=remap, parameter_overrides=[
        Parameter(f'emulator.{k}', value=v) for k, v in emulated.items()]))
    node, inbox = probe(context, add)
    # a robot streams before the gait starts: the first boundary is bracketed
    assert spin_until(lambda: estimator.best_effort is not None
                      and len(estimator.measured) > 10)
    if recorder:
        assert spin_until(lambda: '/robot/odom' in recorder.recording)
        written = bag_stamps(recorder, '/robot/odom')
        # the bag must hold the samples the estimator's first window holds: some before the
        # gait's first boundary (a window takes 4 a side)
        assert spin_until(lambda: len(written) >= 8)
    add(GaitGenerator(context=context, parameter_overrides=gait))
    assert spin_until(lambda: len(inbox['progress']) >= cycles, timeout=20.0)
    if recorder:
        assert spin_until(lambda: recorder.writer.counts.get('/crawler/progress', 0) >= cycles)
        # and every sample the live estimator had when it closed the last cycle
        last = estimator.last_stamp_ns + int(round(emulated.get('clock_offset', 0.0) * NS))
        assert spin_until(lambda: written and written[-1] >= last)
        recorder.close()
    rows = [{kv.key: kv.value for kv in m.status[0].values} for m in inbox['progress']]
    assert spin_until(lambda: len(inbox['summary']) >= cycles)
    summary = {kv.key: kv.value for kv in inbox['summary'][-1].status[0].values}
    # the estimator fits on its 1 s tick, once the cycles are in
    assert spin_until(lambda: inbox['identified'] and {
        kv.key: kv.value for kv in inbox['identified'][-1].status[0].values}['cycles']
        == str(cycles), timeout=5.0)
    identified = {kv.key: kv.value for kv in inbox['identified'][-1].status[0].values}
    return rows, [m.status[0].level for m in inbox['progress']], summary, identified


def test_the_estimator_on_the_emulated_robot_is_within_the_noise(ros):
    rows, levels, summary, _ = robot_run(ros, {'noise': 1e-4, 'clock_offset': 0.0})
    assert [int(r['cycle']) for r in rows] == [1, 2]
    for row in rows:
        error = float(row['measured']) - float(row['predicted'])
        print('per-cycle error', error, 'uncertainty', row['uncertainty'])
        assert abs(error) <= 3.0 * float(row['uncertainty']) + 2e-4
    assert set(levels) == {b'\x00'} and summary['agrees'] == 'True'


def test_a_substrate_other_than_the_configured_one_is_reported(ros):
    # alpha = 2/3 on the robot: (3.15) gives 0.033 m, the configured alpha = 3/4 0.05 m
    rows, levels, summary, identified = robot_run(ros, {'tau_minus': 2.0, 'tau_plus': 1.0})
    # sensor noise 1e-4 m per sample, interpolated at both boundaries: 1e-3 is 5 sd and more
    assert all(float(r['measured']) == pytest.approx(0.1 / 3.0, abs=1e-3) for r in rows)
    assert set(levels) == {b'\x01'} and summary['agrees'] == 'False'
    # alpha = (1 + measured/delta)/2: the 1e-3 above over delta = 0.1, halved: 0.005, doubled
    assert float(rows[-1]['identified_alpha']) == pytest.approx(2.0 / 3.0, abs=0.01)
    # live identification (crawler/identified): the robot's substrate, not the configured one
    assert identified['model'] == 'dry' and identified['cycles'] == '2'
    low, high = float(identified['tau_minus.low']), float(identified['tau_minus.high'])
    print('identified tau_minus', identified['tau_minus.value'], [low, high])
    assert low <= 2.0 / 3.0 <= high and not low <= 0.75 <= high
    assert float(identified['tau_minus.configured']) == 0.75
    # one breather: the comparison says dry and Newtonian fit equally (core.comparison)
    assert identified['fit_equally'] == 'dry newtonian' and identified['preferred'] == ''


def test_a_recorded_robot_run_replays_to_the_same_cycles(ros, tmp_path):
    from crawler_ros.bag.reestimate import reestimate
    rows, _, _, _ = robot_run(ros, {'clock_offset': 5.0, 'seed': 7}, bag=tmp_path / 'bag')
    assert [int(r['cycle']) for r in rows] == [1, 2]
    outcome = reestimate(tmp_path / 'bag', '/robot/odom', clock_offset=-5.0)
    assert outcome.odometry > 50
    assert sorted(outcome.replayed) == [1, 2] and outcome.identical, outcome.differences


def test_the_stroke_goes_out_as_ros2_control_commands(ros):
    from crawler_ros.nodes.gait_generator import GaitGenerator
    from std_msgs.msg import Float64MultiArray
    from trajectory_msgs.msg import JointTrajectory
    context, add, spin_until = ros
    node = add(rclpy.create_node('controllers', context=context))
    forward, trajectories = [], []
    node.create_subscription(Float64MultiArray, '/crawler/commands', forward.append, 100)
    node.create_subscription(JointTrajectory, '/crawler/joint_trajectory',
                             trajectories.append, 10)
    add(GaitGenerator(context=context, parameter_overrides=[
        Parameter('gait.period', value=0.2), Parameter('gait.rate', value=50.0),
        Parameter('gait.cycles', value=2), Parameter('commands.output', value='all'),
        Parameter('commands.joints', value='slider'),
        Parameter('commands.zero_offset', value=0.9)]))
    assert spin_until(lambda: len(trajectories) >= 2 and len(forward) >= 21)
    # the lengths less the zero, in floats: to rounding
    # L = 1.0 at the zero 0.9; L + delta - 0.9
    assert forward[0].data.tolist() == pytest.approx([0.1], rel=1e-12, abs=0.0)
    assert max(m.data[0] for m in forward) == pytest.approx(0.2, rel=1e-12, abs=0.0)
    first = trajectories[0]
    assert first.joint_names == ['slider'] and len(first.points) == 10
    assert first.points[-1].time_from_start.nanosec == 200_000_000
    assert first.points[4].positions[0] == pytest.approx(0.1 + 0.1 * np.sin(np.pi / 2) ** 2,
                                                         rel=1e-12, abs=0.0)


@pytest.mark.parametrize('limit, value, named', [
    ('commands.max_length', 1.05, 'above commands.max_length = 1.05 m'),
    ('commands.min_length', 1.01, 'below commands.min_length = 1.01 m'),
    ('commands.max_rate', 0.2, 'above commands.max_rate = 0.2 m/s')])
def test_a_stroke_beyond_a_limit_is_refused_before_anything_is_sent(ros, limit, value, named):
    from crawler_ros.nodes.gait_generator import GaitGenerator
    context, add, spin_until = ros
    with pytest.raises(SystemExit) as refused:
        GaitGenerator(context=context, parameter_overrides=[Parameter(limit, value=value)])
    message = str(refused.value.code)
    assert named in message and '\n' not in message


def test_the_emulator_moves_on_forward_commands_and_refuses_bad_ones(ros):
    """Float64MultiArray (a forward_command_controller's input): lengths past zero_offset."""
    from crawler_ros.nodes.emulator import Emulator
    from std_msgs.msg import Float64MultiArray
    context, add, spin_until = ros
    emulator = add(Emulator(context=context, parameter_overrides=[
        Parameter('commands.zero_offset', value=0.9), Parameter('emulator.noise', value=0.0),
        Parameter('emulator.drop', value=0.0)]))
    node = add(rclpy.create_node('controller', context=context))
    odom = []
    node.create_subscription(Odometry, '/crawler/odom', odom.append, qos_profile_sensor_data)
    pub = node.create_publisher(Float64MultiArray, '/crawler/commands', 10)
    assert spin_until(lambda: pub.get_subscription_count() >= 1 and len(odom) > 3)
    assert odom[-1].pose.pose.position.x == 0.0  # at rest before any command
    for k in range(11):  # commands 0.1 ... 0.2: L from 1.0 to 1.1 m
        pub.publish(Float64MultiArray(data=[0.1 + 0.01 * k]))
        spin_until(lambda: False, timeout=0.02)
    for bad in ([float('nan')], [0.1, 0.1], [-0.95]):  # NaN, two lengths, L = -0.05 m
        pub.publish(Float64MultiArray(data=bad))
    assert spin_until(lambda: emulator.counts['rejected'] == 3)
    assert emulator.counts['commands'] == 11
    # a dry law extended by delta = 0.1 m: x1 goes back by (1 - alpha) delta (3.15), exactly
    # (commands 0.01 apart in floats: the lengths reach 1.1 to rounding, 1e-15)
    assert spin_until(lambda: odom[-1].pose.pose.position.x == pytest.approx(-0.025, abs=1e-12))
    assert all(np.isfinite(m.pose.pose.position.x) for m in odom)


def test_crawler_run_with_the_emulated_robot_and_its_twin(tmp_path):
    """`crawler run --robot-odom` against the emulator process; then `crawler identify`."""
    import subprocess
    from ament_index_python.packages import get_package_prefix
    from processes import run_against_emulator
    lib = os.path.join(get_package_prefix('crawler_ros'), 'lib', 'crawler_ros')
    noise, rate, period = 1e-4, 87.0, 0.5
    run = run_against_emulator(
        {'noise': noise, 'seed': 3},
        ['--cycles', '3', '--set', f'gait.period={period}', '--timeout', '40',
         '--bag', str(tmp_path / 'bag')])
    out, err = run.stdout, run.stderr
    assert run.returncode == 0, out + err
    document = json.loads(out)
    assert [c['cycle'] for c in document['cycles']] == [1, 2, 3], err
    assert all(abs(c['displacement'] - 0.05) < 1e-3 for c in document['cycles']), document
    assert document['summary']['agrees'] == 'True'
    twin = {t['cycle']: t for t in document['twin']}
    print('twin RMS deviation per cycle', [(c, t['rms'], t['samples'])
                                           for c, t in sorted(twin.items())])
    assert sorted(twin) == [1, 2, 3], document['twin']
    # a cycle covered by the sensor (at least half its nominal samples, after drops) is
    # judged: the deviation is the sensor's noise (RMS ~ noise); a time offset, a twin or a
    # robot at rest meanwhile, or a cycle matched against another give 1e-3 to 2e-2 m
    covered = [t for t in twin.values() if t['samples'] >= 0.5 * rate * period]
    assert len(covered) >= 2, document['twin']
    assert all(0.5 * noise < t['rms'] < 3.0 * noise for t in covered), document['twin']
    identified = subprocess.run(
        [os.path.join(lib, 'crawler'), 'identify', str(tmp_path / 'bag'), '--odom',
         '/robot/odom', '--json'], capture_output=True, text=True, timeout=60)
    assert identified.returncode == 0, identified.stderr
    fit = json.loads(identified.stdout)
    assert fit['model'] == 'dry' and fit['cycles'] == 3
    assert fit['law']['tau_minus']['low'] <= 0.75 <= fit['law']['tau_minus']['high']
