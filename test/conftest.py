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

"""Let the tests see the installed crawler_ros, never the source tree; the `ros` fixture."""

import os
import sys
import time

import pytest

# `python -m pytest` from the repo root puts the root first on sys.path, where the source
# package would shadow the colcon install that the tests are meant to exercise.
_SOURCE_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != _SOURCE_ROOT]
# the tests' shared helpers (test/oracles.py, test/processes.py), importable by name
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

# One DDS domain per test run, kept on loopback, so parallel runs never cross-talk. Shells
# from env.sh take domains 1..49; test runs take one of 50..101 (harness.DOMAINS), claimed
# with a lock file held for the whole run, so two runs on this machine never share one.
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'


def _use_profile():
    # the shipped Fast DDS profile (config/fastdds.xml), before our first participant
    from crawler_ros import dds
    dds.use_profile()


_use_profile()


# The longest files first (`pytest --durations=0`, summed by file), so that make test's two
# workers (pytest -n 2 --dist loadfile) start on them and end together.
LONGEST_FIRST = ('test_system.py', 'test_sweep_cluster.py', 'test_design.py', 'test_faults.py',
                 'test_adapt.py', 'test_cli.py', 'test_bad_input.py', 'test_bag_playback.py',
                 'test_run_bag_check.py', 'test_fuzz.py', 'test_robot.py')


def pytest_collection_modifyitems(items):
    """Put the items of LONGEST_FIRST's files first, in its order (stable: a file keeps its)."""
    rank = {name: place for place, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))


def _claim_domain():
    from crawler_ros.harness import claim_domain
    claimed = claim_domain(os.getpid())
    if claimed is None:
        raise RuntimeError('no free ROS domain in 50..101 for this test run')
    return claimed


_DOMAIN, _DOMAIN_LOCK = _claim_domain()
os.environ['ROS_DOMAIN_ID'] = str(_DOMAIN)

# Every rclpy node made by the current file's tests, held until the file ends so that the
# check below does not hang on when the garbage collector runs. A node never destroyed keeps
# its participant, its latched messages and its heartbeat on the run's domain, where the next
# file's nodes would hear it as a live peer.
_NODES = []


def _track_nodes():
    from rclpy.node import Node
    made = Node.__init__

    def tracked(self, *args, **kwargs):
        made(self, *args, **kwargs)
        _NODES.append(self)
    Node.__init__ = tracked


_track_nodes()


@pytest.fixture(autouse=True, scope='module')
def _no_node_outlives_its_file():
    """Fail the file whose tests left a node undestroyed (destroy_node empties _publishers)."""
    yield
    left = [node for node in _NODES if node._publishers]
    names = sorted(node.get_fully_qualified_name() for node in left)
    for node in left:
        node.destroy_node()
    _NODES.clear()
    assert not left, f'nodes this file made and never destroyed: {names}'


@pytest.fixture
def another_domain():
    """Claim a second domain of harness.DOMAINS for one test (its lock held meanwhile)."""
    from crawler_ros.harness import claim_domain
    claimed = claim_domain(os.getpid() + 26, avoid={_DOMAIN})
    if claimed is None:
        raise RuntimeError('no second free ROS domain in 50..101 for this test')
    domain, lock = claimed
    try:
        yield domain
    finally:
        lock.close()


@pytest.fixture
def ros():
    """
    Nodes in-process: a fresh rclpy context and executor; (context, add, spin_until).

    `add(node)` spins the node with the others; `spin_until(condition, timeout)` spins until
    `condition()` holds or the timeout [s] ends, and returns `condition()`.
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    context = rclpy.context.Context()
    rclpy.init(context=context)
    executor = SingleThreadedExecutor(context=context)
    nodes = []

    def add(node):
        nodes.append(node)
        executor.add_node(node)
        return node

    def spin_until(condition, timeout=10.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and not condition():
            executor.spin_once(timeout_sec=0.02)
        return condition()

    yield context, add, spin_until
    for node in nodes:
        node.destroy_node()
    executor.shutdown()
    rclpy.try_shutdown(context=context)


@pytest.fixture
def listening():
    """
    Return a context manager: a node on the setpoints, the gait and the progress.

    `with listening(context) as inbox:` spins it in a thread of its own (a listener spun
    with the nodes under test takes one message per spin and falls behind a fast run), and
    `inbox` holds what each topic received: every setpoint (the stream is 10000 deep).
    """
    import contextlib
    import threading

    import rclpy
    from crawler_ros.nodes.qos import PROGRESS_QOS, SETPOINT_QOS
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String

    @contextlib.contextmanager
    def listen(context):
        node = rclpy.create_node('listener', context=context)
        inbox = {'progress': [], 'gait': [], 'setpoints': []}
        node.create_subscription(DiagnosticArray, '/crawler/progress',
                                 inbox['progress'].append, PROGRESS_QOS)
        # deeper than the latched writer: every description, a second one close behind
        node.create_subscription(String, '/crawler/gait', inbox['gait'].append, QoSProfile(
            depth=10, reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL))
        node.create_subscription(JointState, '/crawler/setpoints', inbox['setpoints'].append,
                                 SETPOINT_QOS)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        thread = threading.Thread(target=executor.spin, daemon=True)
        thread.start()
        try:
            yield inbox
        finally:
            executor.shutdown(timeout_sec=5.0)
            thread.join(timeout=5.0)
            node.destroy_node()
    return listen


def _plain(value):
    """Return a decoded message as dicts, lists and numbers, whichever library decoded it."""
    import dataclasses
    import numpy as np
    if dataclasses.is_dataclass(value):  # rosbags (its `__msgtype__` is no field of ROS)
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)
                if not f.name.startswith('__')}
    if hasattr(value, '__slots__') and not isinstance(value, (str, bytes)):  # mcap_ros2
        return {name: _plain(getattr(value, name)) for name in value.__slots__}
    if isinstance(value, np.ndarray):
        return [_plain(v) for v in value.tolist()]
    if isinstance(value, (bytes, bytearray, memoryview)):
        return list(bytes(value))
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value.item() if isinstance(value, np.generic) else value


def read_as_foxglove(bag) -> int:
    """
    Read every message of a bag's MCAP files with the `mcap` library and mcap-ros2-support.

    That is Foxglove's reader and decoders, independent of rosbags and of our code. Each
    file must have its summary (its statistics agreeing with metadata.yaml), and every
    message must decode and equal what rosbags reads: same topics, stamps, bytes and
    field values. Returns the count of messages.
    """
    from pathlib import Path
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import get_typestore, Stores
    import yaml
    bag = Path(bag)
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['storage_identifier'] == 'mcap', info['storage_identifier']
    expected = {}
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for connection, timestamp, raw in reader.messages():
            key = (connection.topic, timestamp, bytes(raw))
            expected.setdefault(key, []).append(
                _plain(reader.deserialize(raw, connection.msgtype)))
    count = 0
    for entry in info['files']:
        with open(bag / entry['path'], 'rb') as stream:
            reader = make_reader(stream, decoder_factories=[DecoderFactory()])
            summary = reader.get_summary()
            assert summary is not None and summary.statistics is not None, entry['path']
            assert summary.statistics.message_count == entry['message_count'], entry
            for _, channel, message, decoded in reader.iter_decoded_messages():
                key = (channel.topic, message.log_time, bytes(message.data))
                assert key in expected and expected[key], (entry['path'], key[:2])
                assert _plain(decoded) == expected[key].pop(), (entry['path'], key[:2])
                count += 1
    assert not any(expected.values()), 'rosbags reads messages that the mcap reader does not'
    assert count == info['message_count']
    return count


@pytest.fixture
def foxglove_read():
    """`read_as_foxglove(bag)`: the bag read whole by the `mcap` library; its count."""
    return read_as_foxglove


@pytest.fixture
def stop():
    """Stop a process as `processes.stop_process` does: SIGINT, then SIGKILL; what it wrote."""
    from processes import stop_process
    return stop_process
