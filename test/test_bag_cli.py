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

"""`crawler bag info | repair | play` on bags made in tmp_path, through `crawler` itself."""

import json
import os
import threading
import time

from crawler_ros import cli
from crawler_ros.bag import BagWriter
from crawler_ros.bag.metadata import qos_from_dicts
from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosbags.typesys import get_typestore, Stores
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String

STORE = get_typestore(Stores.ROS2_JAZZY)
T = STORE.types
INFINITE = {'sec': 9223372036, 'nsec': 854775807}


def qos(reliability: str, durability: str) -> tuple:
    return qos_from_dicts([{
        'history': 'unknown', 'depth': 0, 'reliability': reliability, 'durability': durability,
        'deadline': INFINITE, 'lifespan': INFINITE, 'liveliness': 'automatic',
        'liveliness_lease_duration': INFINITE, 'avoid_ros_namespace_conventions': False}])


LATCHED, RELIABLE = qos('reliable', 'transient_local'), qos('reliable', 'volatile')
GAIT = {'type': 'breathing', 'stroke': {'kind': 'breathing', 'period': 1.0, 'amplitude': 0.1}}
CONFIG = {'body': {'length': 1.0, 'segments': 1},
          'friction': {'tau_minus': 3.0, 'tau_plus': 1.0, 'mu_minus': 0.0, 'mu_plus': 0.0}}
START = 1_700_000_000_000_000_000


def serialize(msg) -> bytes:
    return bytes(STORE.serialize_cdr(msg, msg.__msgtype__))


def header(ns: int):
    return T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](
        sec=ns // 10**9, nanosec=ns % 10**9), frame_id='')


def progress(cycle: int):
    status = T['diagnostic_msgs/msg/DiagnosticStatus'](
        level=0, name='estimator', message='ok', hardware_id='',
        values=[T['diagnostic_msgs/msg/KeyValue'](key=k, value=v) for k, v in
                (('cycle', str(cycle)), ('measured', '0.05'), ('predicted', '0.05'))])
    return T['diagnostic_msgs/msg/DiagnosticArray'](header=header(0), status=[status])


def make_bag(path, storage: str = 'mcap', gait_type: str = 'std_msgs/msg/String'):
    """Write a small crawler bag: gait, config, 20 setpoints over 0.2 s, three cycles."""
    writer = BagWriter(path, storage).open()
    writer.add_topic('/crawler/gait', gait_type, LATCHED)
    writer.add_topic('/crawler/config', 'std_msgs/msg/String', LATCHED)
    writer.add_topic('/crawler/setpoints', 'sensor_msgs/msg/JointState', RELIABLE)
    writer.add_topic('/crawler/progress', 'diagnostic_msgs/msg/DiagnosticArray', LATCHED)
    string = T['std_msgs/msg/String']
    if gait_type == 'std_msgs/msg/String':
        writer.write('/crawler/gait', START, serialize(string(data=json.dumps(GAIT))))
    writer.write('/crawler/config', START, serialize(string(data=json.dumps(CONFIG))))
    for seq in range(20):
        stamp = START + seq * 10_000_000
        writer.write('/crawler/setpoints', stamp, serialize(T['sensor_msgs/msg/JointState'](
            header=header(seq * 10**9), name=['segment_0'], position=np.array([1.0 + seq]),
            velocity=np.array([0.0]), effort=np.array([], dtype=np.float64))))
        if seq % 6 == 5:
            writer.write('/crawler/progress', stamp, serialize(progress(seq // 6 + 1)))
    writer.close()
    return path


def run(*argv) -> int:
    return cli.main(list(argv))


def test_info(tmp_path, capsys):
    bag = make_bag(tmp_path / 'bag')
    assert run('bag', 'info', str(bag)) == 0
    out = capsys.readouterr().out
    assert 'storage:    mcap' in out
    assert 'duration:   0.190 s' in out
    assert 'messages:   25' in out
    assert '/crawler/setpoints' in out and 'sensor_msgs/msg/JointState' in out
    assert 'reliable/transient_local' in out
    assert 'stroke:     breathing' in out and '"amplitude": 0.1' in out
    assert 'friction.tau_minus=3.0' in out and 'body.length=1.0' in out
    assert 'cycles:     3' in out
    assert run('bag', 'info', '--json', str(bag)) == 0
    result = json.loads(capsys.readouterr().out)
    assert result['cycles'] == 3 and result['gait'] == GAIT and result['config'] == CONFIG
    counts = {t['name']: t['count'] for t in result['topics']}
    assert counts == {'/crawler/gait': 1, '/crawler/config': 1, '/crawler/setpoints': 20,
                      '/crawler/progress': 3}


def test_crawler_command_finds_the_bag_verb(tmp_path, capsys):
    bag = make_bag(tmp_path / 'bag', 'sqlite3')
    assert cli.main(['bag', 'info', str(bag)]) == 0
    assert 'storage:    sqlite3' in capsys.readouterr().out


def one_error_line(capsys) -> str:
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert 'Traceback' not in captured.err
    return lines[0]


def test_errors_are_one_line_and_exit_2(tmp_path, capsys):
    assert run('bag', 'info', str(tmp_path / 'missing')) == 2
    assert 'no such bag' in one_error_line(capsys)

    killed = tmp_path / 'killed'
    writer = BagWriter(killed).open()
    writer.add_topic('/crawler/config', 'std_msgs/msg/String', LATCHED)
    os.close(writer._journal_fd)  # abandoned without close(), as by SIGKILL
    assert run('bag', 'info', str(killed)) == 2
    assert f'crawler bag repair {killed}' in one_error_line(capsys)
    assert run('bag', 'play', str(killed)) == 2
    assert 'no metadata.yaml' in one_error_line(capsys)
    assert run('bag', 'repair', str(killed)) == 0
    assert 'repaired' in capsys.readouterr().out
    assert run('bag', 'info', str(killed)) == 0
    capsys.readouterr()

    truncated = make_bag(tmp_path / 'truncated')
    victim = truncated / 'truncated_0.mcap'
    victim.write_bytes(victim.read_bytes()[:200])
    assert run('bag', 'info', str(truncated)) == 2
    assert 'cannot read bag' in one_error_line(capsys)

    wrong = make_bag(tmp_path / 'wrong', gait_type='sensor_msgs/msg/JointState')
    assert run('bag', 'info', str(wrong)) == 2
    line = one_error_line(capsys)
    assert '/crawler/gait' in line and 'expected std_msgs/msg/String' in line

    assert run('bag', 'play', str(make_bag(tmp_path / 'ok')), '--topics', '/nope') == 2
    assert 'not in bag' in one_error_line(capsys)
    with pytest.raises(SystemExit):
        run('bag', 'play', str(tmp_path / 'ok'), '--rate', '0')


def test_play(tmp_path, monkeypatch, capsys):
    domain = 150 + (os.getpid() * 7 + 40) % 51
    monkeypatch.setenv('ROS_DOMAIN_ID', str(domain))
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    bag = make_bag(tmp_path / 'bag')
    context = Context()
    rclpy.init(context=context, domain_id=domain)
    node = rclpy.create_node('listener', context=context)
    got = {'setpoints': [], 'gait': [], 'config': [], 'progress': [], 'clock': []}
    received = []  # monotonic receipt times of the setpoints

    def on_setpoint(msg):
        received.append(time.monotonic())
        got['setpoints'].append(msg)
    node.create_subscription(JointState, '/crawler/setpoints', on_setpoint,
                             QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    latched = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    node.create_subscription(String, '/crawler/gait', got['gait'].append, latched)
    node.create_subscription(String, '/crawler/config', got['config'].append, latched)
    node.create_subscription(DiagnosticArray, '/crawler/progress', got['progress'].append,
                             latched)
    node.create_subscription(Clock, '/clock', got['clock'].append, QoSProfile(depth=100))
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    try:
        # played once every topic's subscriber here is matched: reliable, none is lost
        started = time.monotonic()
        assert run('bag', 'play', str(bag), '--rate', '2.0', '--wait', '20',
                   '--wait-for-subscribers') == 0
        elapsed = time.monotonic() - started
        # reliable writers acknowledged at the player's exit: delivered, maybe not taken
        end = time.monotonic() + 5.0
        while (len(got['setpoints']) < 20 or len(got['progress']) < 3) \
                and time.monotonic() < end:
            time.sleep(0.05)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        spinner.join(timeout=5.0)
    assert 'played 25 messages' in capsys.readouterr().out
    assert [m.header.stamp.sec for m in got['setpoints']] == list(range(20))
    assert [json.loads(m.data) for m in got['gait']] == [GAIT]
    assert [json.loads(m.data) for m in got['config']] == [CONFIG]
    assert [m.status[0].values[0].value for m in got['progress']] == ['1', '2', '3']
    # /clock from the recorded stamps, since the bag has none
    clocks = [c.clock.sec * 10**9 + c.clock.nanosec for c in got['clock']]
    assert clocks and clocks[0] == START and clocks == sorted(clocks)
    # it played once matched, not after the 20 s bound
    assert elapsed < 20.0, elapsed
    # the recorded timing at rate 2: 19 steps of 10 ms in 95 ms (10 ms of slack: the first
    # receipt may be later than the last by the transport's jitter)
    assert received[-1] - received[0] >= 0.095 - 0.010, received
