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
The recorder as a process: killed, it loses about a second; stopped, it loses nothing.

A publisher in this process sends a numbered JointState stream at 200 Hz (the number in
header.stamp.sec) to a recorder started as `python -m crawler_ros.nodes.recorder` on a
private ROS domain; the bag it leaves is then checked with rosbags and, for MCAP, read
whole by the `mcap` library with mcap-ros2-support (`read_as_foxglove`, test/conftest.py).
"""

import os
import signal
import subprocess
import sys
import time

from crawler_ros.bag import read_messages, repair
from crawler_ros.bag.writer import JOURNAL
from diagnostic_msgs.msg import DiagnosticArray
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosbags.rosbag2 import Reader
from sensor_msgs.msg import JointState
from std_msgs.msg import String
import yaml

RATE = 200.0
# A kill loses what was not flushed (MCAP) or the open file (sqlite3): at most a second
# old, plus scheduling slack on a busy machine.
LOSS_BOUND = 1.5


def domain_id(offset: int) -> int:
    """Return this test run's own ROS domain (test/conftest.py claims it for the run)."""
    return int(os.environ['ROS_DOMAIN_ID'])


class Talker:
    """A numbered JointState stream and a latched gait, in a context of its own."""

    def __init__(self, domain: int):
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node('talker', context=self.context)
        # as the gait generator offers them: transient local, so the stream's start is not
        # lost to the moment between the talker's and the recorder's view of the match
        self.pub = self.node.create_publisher(
            JointState, '/crawler/setpoints',
            QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self.gait = self.node.create_publisher(
            String, '/crawler/gait', QoSProfile(
                depth=1, reliability=ReliabilityPolicy.RELIABLE,
                durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self.gait.publish(String(data='{"type": "breathing"}'))
        self.sent = []
        # the recorder's acknowledgement: its bag status counts the messages it has written
        self.written = -1
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_health, 10)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def _on_health(self, msg):
        for status in msg.status:
            if status.name.endswith('recorder: bag'):
                values = {kv.key: kv.value for kv in status.values}
                self.written = max(self.written, int(values['messages']))

    def wait_until_written(self, count: int, timeout: float = 20.0):
        """Spin until the recorder says it has written `count` messages (its 1 s status)."""
        end = time.monotonic() + timeout
        while self.written < count:
            assert time.monotonic() < end, f'the recorder wrote {self.written} of {count}'
            self.executor.spin_once(timeout_sec=0.05)

    def wait_for_recorder(self, timeout: float = 20.0):
        end = time.monotonic() + timeout
        while self.pub.get_subscription_count() == 0:
            assert time.monotonic() < end, 'the recorder never subscribed'
            time.sleep(0.02)

    def publish_for(self, seconds: float):
        start = time.monotonic()
        while time.monotonic() - start < seconds:
            seq = len(self.sent)
            msg = JointState(name=['segment_0'], position=[float(seq)])
            msg.header.stamp.sec = seq
            self.pub.publish(msg)
            self.sent.append(time.monotonic())
            time.sleep(max(0.0, start + (seq + 1) / RATE - time.monotonic()))

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def start_recorder(tmp_path, bag, storage: str, domain: int, *params: str):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    log = open(tmp_path / 'recorder.log', 'w')
    # cwd outside the repo: the recorder must come from the install (PYTHONPATH)
    process = subprocess.Popen(
        [sys.executable, '-m', 'crawler_ros.nodes.recorder', '--ros-args',
         '-p', f'recorder.output:={bag}', '-p', f'recorder.storage:={storage}',
         *[arg for param in params for arg in ('-p', param)]],
        cwd=tmp_path, env=env, stdout=log, stderr=subprocess.STDOUT)
    return process, log


def stop(process, log):
    if process.poll() is None:
        process.kill()
        process.wait(timeout=10)
    log.close()


def recorded_numbers(bag) -> list:
    return [m.header.stamp.sec for _, _, _, m in read_messages(bag, ['/crawler/setpoints'])]


def bag_files(bag) -> list:
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    return info['relative_file_paths']


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_sigkill_loses_at_most_the_last_second(tmp_path, storage, foxglove_read):
    bag = tmp_path / 'bag'
    domain = domain_id(10 + (storage == 'sqlite3'))
    process, log = start_recorder(tmp_path, bag, storage, domain)
    talker = None
    try:
        talker = Talker(domain)
        talker.wait_for_recorder()
        talker.publish_for(3.0)
        killed_at = time.monotonic()
        process.send_signal(signal.SIGKILL)
        process.wait(timeout=10)
    finally:
        if talker is not None:
            talker.close()
        stop(process, log)
    assert not (bag / 'metadata.yaml').exists()
    report = repair(bag)
    with Reader(bag) as reader:  # rosbags reads the repaired bag as any other
        assert reader.message_count == report.messages
        assert '/crawler/gait' in {c.topic for c in reader.connections}
    numbers = recorded_numbers(bag)
    sent = talker.sent
    # a prefix of the stream: nothing missing in the middle
    assert numbers == list(range(len(numbers)))
    lost = len(sent) - len(numbers)
    window = killed_at - sent[len(numbers)] if lost else 0.0
    print(f'\n{storage}: published {len(sent)}, recorded {len(numbers)}, lost {lost} '
          f'(the last {window:.3f} s before the kill)')
    must_have = sum(1 for t in sent if t <= killed_at - LOSS_BOUND)
    assert len(numbers) >= must_have, (len(numbers), must_have)
    if storage == 'mcap':
        # one file, recovered from its complete chunks, read whole by the mcap library
        assert bag_files(bag) == ['bag_0.mcap'] and report.recovered == ['bag_0.mcap']
        assert foxglove_read(bag) == report.messages


@pytest.mark.parametrize('storage,sig', [
    (storage, sig) for sig in (signal.SIGINT, signal.SIGTERM) for storage in ('mcap', 'sqlite3')
], ids=lambda value: getattr(value, 'name', value))
def test_sigint_and_sigterm_close_the_bag(tmp_path, storage, sig, foxglove_read):
    bag = tmp_path / 'bag'
    domain = domain_id(20 + 2 * (storage == 'sqlite3') + (sig == signal.SIGTERM))
    # MCAP, asked for files of a second: the 1.5 s stream makes two or three
    limit = ['recorder.max_bag_duration:=1'] if storage == 'mcap' else []
    process, log = start_recorder(tmp_path, bag, storage, domain, *limit)
    talker = None
    try:
        talker = Talker(domain)
        talker.wait_for_recorder()
        talker.publish_for(1.5)
        # every message written (the stream and the gait), not necessarily in a closed split
        talker.wait_until_written(len(talker.sent) + 1)
        process.send_signal(sig)
        code = process.wait(timeout=15)
    finally:
        if talker is not None:
            talker.close()
        stop(process, log)
    output = (tmp_path / 'recorder.log').read_text()
    assert code == 0, output
    assert 'bag closed' in output
    assert (bag / 'metadata.yaml').is_file()
    assert not (bag / JOURNAL).exists()
    assert recorded_numbers(bag) == list(range(len(talker.sent)))
    # the acknowledgement counted these two streams, and nothing else was recorded
    assert {topic for topic, _, _, _ in read_messages(bag)} == {'/crawler/setpoints',
                                                                '/crawler/gait'}
    assert repair(bag).was_whole
    if storage == 'mcap':
        assert 2 <= len(bag_files(bag)) <= 3, bag_files(bag)
        assert foxglove_read(bag) == repair(bag).messages
