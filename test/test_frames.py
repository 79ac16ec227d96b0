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
REP 105's odom -> base_link: the core's transform, the parameters, the simulator's hook.

tf2_msgs has no PyPI wheel, so the /tf path runs against a stand-in tf2_msgs.msg (as
test_launch runs the launch file against stand-in launch modules): TFMessage is a plain
holder of its transforms, the TransformStamped in it the real geometry_msgs one, and the
node's publisher on /tf a recorder. Where tf2_msgs is importable the real one is used.
"""

import importlib.util
import math
import sys
import types

from builtin_interfaces.msg import Time

from crawler_ros.core import frames
from crawler_ros.core import params as schema
from crawler_ros.nodes import cdr
from crawler_ros.nodes.odom_tf import OdomTf, TF_PERIOD_NS
from crawler_ros.nodes.simulator import Simulator
from nav_msgs.msg import Odometry
import pytest
import rclpy
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Header
from visualization_msgs.msg import MarkerArray

TF2_MSGS = importlib.util.find_spec('tf2_msgs') is not None


def test_transform_is_x1_along_x_unrotated():
    tf = frames.odom_to_base(-0.125, 3 * frames.NS + 7)
    assert (tf.sec, tf.nanosec) == (3, 7)
    assert (tf.frame_id, tf.child_frame_id) == ('odom', 'base_link')
    assert tf.translation == (-0.125, 0.0, 0.0)
    assert tf.rotation == (0.0, 0.0, 0.0, 1.0)
    assert math.fsum(q * q for q in tf.rotation) == 1.0


def test_series_matches_the_stamps_and_positions():
    stamps = [0, 999_999_999, 1_000_000_000, 2_500_000_000]
    series = frames.odom_to_base_series([0.0, 0.1, 0.2, 0.3], stamps, 'r1/odom', 'r1/base')
    seconds = [(t.sec, t.nanosec) for t in series]
    assert seconds == [(0, 0), (0, 999_999_999), (1, 0), (2, 500_000_000)]
    assert [t.translation[0] for t in series] == [0.0, 0.1, 0.2, 0.3]
    assert {t.frame_id for t in series} == {'r1/odom'}
    with pytest.raises(ValueError, match='positions for'):
        frames.odom_to_base_series([0.0], [0, 1])


@pytest.mark.parametrize('x1, stamp, words', [(math.nan, 0, 'not finite'),
                                              (math.inf, 0, 'not finite'),
                                              (0.0, -1, 'before time 0')])
def test_no_nan_and_no_negative_stamp(x1, stamp, words):
    with pytest.raises(ValueError, match=words):
        frames.odom_to_base(x1, stamp)


@pytest.mark.parametrize('prefix, expected', [('', 'odom'), ('r1', 'r1/odom'),
                                              ('r1/', 'r1/odom'), ('/r1', 'r1/odom'),
                                              ('a/b', 'a/b/odom')])
def test_prefix(prefix, expected):
    assert frames.prefixed(prefix, 'odom') == expected


@pytest.mark.parametrize('name, value, words', [
    ('frames.odom_frame_id', '', 'must not be empty'),
    ('frames.base_frame_id', '/base_link', 'must not start with "/"'),
    ('frames.tf_frame_prefix', 'r 1', 'white space'),
    ('frames.publish_tf', 1, 'type bool')])
def test_bad_frame_parameters_are_refused_by_name(name, value, words):
    with pytest.raises(schema.ParamError, match=words) as error:
        schema.check_value(name, value)
    assert name in str(error.value)


def test_frame_defaults_are_those_of_diff_drive_controller():
    assert schema.DEFAULTS['frames.odom_frame_id'] == 'odom'
    assert schema.DEFAULTS['frames.base_frame_id'] == 'base_link'
    assert schema.DEFAULTS['frames.tf_frame_prefix'] == ''
    assert schema.DEFAULTS['frames.publish_tf'] is True


def test_odometry_carries_the_frame_ids():
    template = cdr.odometry_template('r1/odom', 'r1/base_link')
    template.set_stamp(5)
    template.set_double('x', 0.25)
    msg = deserialize_message(template.data(), Odometry)
    assert (msg.header.frame_id, msg.child_frame_id) == ('r1/odom', 'r1/base_link')
    assert cdr.odometry_stamp_x(template.data()) == (5, 0.25)


class FakeNode:
    """What OdomTf uses of a node: a logger and a publisher factory."""

    def __init__(self):
        self.warnings, self.published = [], []

    def get_logger(self):
        return self

    def warn(self, text):
        self.warnings.append(text)

    def create_publisher(self, msg_type, topic, qos):
        assert topic == '/tf'
        return self

    def publish(self, msg):
        self.published.append(msg)


@pytest.mark.skipif(TF2_MSGS, reason='tf2_msgs is importable here: /tf is published')
def test_without_tf2_msgs_the_simulator_says_so_once_and_goes_on():
    node = FakeNode()
    tf = OdomTf(node, 'odom', 'base_link')
    for k in range(100):
        tf.publish(0.001 * k, k * TF_PERIOD_NS)
    assert len(node.warnings) == 1 and 'tf2_msgs' in node.warnings[0], node.warnings
    assert node.published == []


class StandInTFMessage:
    """tf2_msgs/msg/TFMessage as OdomTf builds it: geometry_msgs/TransformStamped[] transforms."""

    def __init__(self, transforms=()):
        self.transforms = list(transforms)


@pytest.fixture
def tf2_msgs(monkeypatch):
    """Return TFMessage: tf2_msgs's where it is importable, else the stand-in, importable."""
    if TF2_MSGS:
        from tf2_msgs.msg import TFMessage
        return TFMessage
    package, module = types.ModuleType('tf2_msgs'), types.ModuleType('tf2_msgs.msg')
    module.TFMessage, package.msg = StandInTFMessage, module
    monkeypatch.setitem(sys.modules, 'tf2_msgs', package)
    monkeypatch.setitem(sys.modules, 'tf2_msgs.msg', module)
    return StandInTFMessage


def test_with_tf2_msgs_the_transform_goes_to_tf_at_most_every_period(tf2_msgs):
    node = FakeNode()
    tf = OdomTf(node, 'r1/odom', 'r1/base_link')
    for k in range(10):
        tf.publish(0.5 * k, k * TF_PERIOD_NS // 2)  # twice per period
    assert node.warnings == [] and len(node.published) == 5
    assert all(isinstance(m, tf2_msgs) and len(m.transforms) == 1 for m in node.published)
    last = node.published[-1].transforms[0]
    assert (last.header.frame_id, last.child_frame_id) == ('r1/odom', 'r1/base_link')
    assert last.transform.translation.x == 4.0 and last.transform.rotation.w == 1.0
    assert (last.header.stamp.sec, last.header.stamp.nanosec) == (0, 8 * TF_PERIOD_NS // 2)


def test_the_simulator_puts_x1_on_tf(tf2_msgs, monkeypatch):
    """The simulator's own /tf path: each setpoint's x1 at its stamp, at most every period."""
    published = []

    class Recorder:

        def publish(self, msg):
            published.append(msg)

        def destroy(self):
            pass
    create_publisher = rclpy.node.Node.create_publisher

    def create(node, msg_type, topic, *args, **kwargs):
        if msg_type is tf2_msgs and not TF2_MSGS:     # no type support for the stand-in
            assert topic == '/tf'
            return Recorder()
        return create_publisher(node, msg_type, topic, *args, **kwargs)
    monkeypatch.setattr(rclpy.node.Node, 'create_publisher', create)
    context = rclpy.context.Context()
    rclpy.init(context=context)
    try:
        sim = Simulator(context=context, parameter_overrides=[
            Parameter('frames.tf_frame_prefix', value='r1')])
        assert sim.tf is not None and sim.tf.publisher is not None
        step_ns = TF_PERIOD_NS // 4
        positions = []
        for k in range(12):                       # a breather: 1.0 -> 1.11 m and back
            length = 1.0 + 0.01 * min(k, 11 - k)
            sim._on_setpoint(JointState(position=[length], header=Header(
                stamp=Time(sec=0, nanosec=k * step_ns))))
            positions.append((k * step_ns, sim.x1))
        if TF2_MSGS:
            return                                # published on the real /tf
        assert sim.counts['integrated'] == 12 and positions[-1][1] != 0.0
        # one transform per TF_PERIOD_NS of stamp time: setpoints 0, 4, 8
        expected = positions[::4]
        assert len(published) == len(expected)
        for msg, (stamp, x1) in zip(published, expected):
            (tf,) = msg.transforms
            assert (tf.header.frame_id, tf.child_frame_id) == ('r1/odom', 'r1/base_link')
            assert tf.header.stamp.sec * frames.NS + tf.header.stamp.nanosec == stamp
            assert tf.transform.translation.x == x1
            assert (tf.transform.translation.y, tf.transform.translation.z) == (0.0, 0.0)
            assert tf.transform.rotation.w == 1.0
        sim.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


def test_simulator_uses_the_frame_parameters(ros):
    context, add, spin_until = ros
    sim = add(Simulator(context=context, parameter_overrides=[
        Parameter('frames.tf_frame_prefix', value='r1'),
        Parameter('frames.base_frame_id', value='tail')]))
    probe = add(rclpy.create_node('frames_probe', context=context))
    inbox = {'odom': [], 'markers': []}
    reliable = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    probe.create_subscription(Odometry, '/crawler/odom', inbox['odom'].append, reliable)
    probe.create_subscription(MarkerArray, '/crawler/markers', inbox['markers'].append, 10)
    pub = probe.create_publisher(JointState, '/crawler/setpoints', reliable)
    spin_until(lambda: pub.get_subscription_count() >= 1, 10.0)
    for k, length in enumerate((1.0, 1.05, 1.1)):
        pub.publish(JointState(position=[length], header=Header(
            stamp=Time(sec=0, nanosec=k * 100_000_000))))
    spin_until(lambda: len(inbox['odom']) >= 3 and inbox['markers'], 10.0)
    assert len(inbox['odom']) == 3 and inbox['markers']
    assert {(m.header.frame_id, m.child_frame_id) for m in inbox['odom']} == {
        ('r1/odom', 'r1/tail')}
    assert inbox['markers'][0].markers[0].header.frame_id == 'r1/odom'
    # without tf2_msgs (and no stand-in) the simulator goes on without /tf
    assert sim.tf is not None and (sim.tf.publisher is not None) == TF2_MSGS
