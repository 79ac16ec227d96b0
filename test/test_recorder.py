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

"""The recorder node in-process: a fresh context, a publisher node, assertions on the bag."""

import json
import os
import time
import types

from crawler_ros.nodes.faults import recorder_faults, RecorderFaults
from crawler_ros.nodes.recorder import Recorder, RecorderError
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from participants import own_participant, SpunInTurn
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosbags.interfaces import QosDurability, QosReliability
from rosbags.rosbag2 import Reader
from rosbags.typesys import get_typestore, Stores
from sensor_msgs.msg import JointState
from std_msgs.msg import String
import yaml

STORE = get_typestore(Stores.ROS2_JAZZY)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


def domain_id(offset: int) -> int:
    """Return this test run's own ROS domain (test/conftest.py claims it for the run)."""
    return int(os.environ['ROS_DOMAIN_ID'])


@pytest.fixture
def context(monkeypatch):
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain_id(1))
    yield ctx
    rclpy.try_shutdown(context=ctx)


def spun_with_health(context, *nodes):
    """Return an executor spinning `nodes` and a /diagnostics listener, and what it heard."""
    health = []
    listener = rclpy.create_node('listener', context=context)
    listener.create_subscription(DiagnosticArray, '/diagnostics', health.append, 10)
    executor = SingleThreadedExecutor(context=context)
    for node in (*nodes, listener):
        executor.add_node(node)
    return executor, health


def spin_until(executor, condition, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.02)
        if condition():
            return True
    return False


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_records_every_topic_with_its_qos(context, tmp_path, storage):
    bag = tmp_path / 'bag'
    talker = rclpy.create_node('talker', context=context)
    gait_pub = talker.create_publisher(String, '/crawler/gait', LATCHED)
    # published before the recorder exists: transient local must bring it in anyway
    gait_pub.publish(String(data='{"type": "breathing"}'))
    setpoint_pub = talker.create_publisher(JointState, '/crawler/setpoints', RELIABLE)
    recorder = Recorder(context=context, parameter_overrides=[
        Parameter('recorder.output', value=str(bag)),
        Parameter('recorder.storage', value=storage),
        Parameter('recorder.topics', value='/rosout /parameter_events /diagnostics')])
    executor, health = spun_with_health(context, talker, recorder)
    try:
        assert spin_until(executor, lambda: '/crawler/setpoints' in recorder.recording, 10.0)
        assert spin_until(executor, lambda: setpoint_pub.get_subscription_count() > 0, 5.0)
        for seq in range(50):
            msg = JointState(name=['segment_0'], position=[float(seq)])
            msg.header.stamp.sec = seq
            setpoint_pub.publish(msg)
            executor.spin_once(timeout_sec=0.001)
        # a topic that appears later is picked up by the next poll
        late_pub = talker.create_publisher(String, '/crawler/late', RELIABLE)
        assert spin_until(executor, lambda: late_pub.get_subscription_count() > 0, 10.0)
        late_pub.publish(String(data='late'))
        counts = recorder.writer.counts
        assert spin_until(executor, lambda: counts.get('/crawler/setpoints') == 50
                          and counts.get('/crawler/late') and counts.get('/crawler/gait'), 10.0)
        assert spin_until(executor, lambda: any(
            kv.key == 'messages' for a in health for s in a.status for kv in s.values), 5.0)
    finally:
        path = stop(executor, recorder)
    assert path == bag
    assert (bag / 'metadata.yaml').is_file()
    with Reader(bag) as reader:
        topics = {c.topic: c for c in reader.connections}
        for name in ('/crawler/gait', '/crawler/setpoints', '/crawler/late', '/rosout',
                     '/parameter_events', '/diagnostics'):
            assert name in topics, name
        assert topics['/crawler/setpoints'].msgcount == 50
        assert topics['/crawler/gait'].msgcount == 1
        assert topics['/crawler/late'].msgcount == 1
        gait_qos = topics['/crawler/gait'].ext.offered_qos_profiles
        assert gait_qos and gait_qos[0].durability == QosDurability.TRANSIENT_LOCAL
        assert gait_qos[0].reliability == QosReliability.RELIABLE
        assert topics['/crawler/setpoints'].ext.offered_qos_profiles[0].durability == \
            QosDurability.VOLATILE
        seqs = [STORE.deserialize_cdr(raw, c.msgtype).header.stamp.sec
                for c, _, raw in reader.messages([topics['/crawler/setpoints']])]
        stamps = [t for _, t, _ in reader.messages([topics['/crawler/setpoints']])]
    assert seqs == list(range(50))
    # receive time, system clock (no use_sim_time): within this test's run
    assert abs(stamps[0] / 1e9 - time.time()) < 60.0
    status = health[-1].status[0]
    assert status.name.endswith('recorder: bag')
    assert {kv.key for kv in status.values} >= {'messages', 'topics', 'drops'}


def test_invalid_storage_is_rejected_with_a_reason(context, tmp_path):
    with pytest.raises(RecorderError, match='recorder.storage must be one of mcap, sqlite3'):
        Recorder(context=context, parameter_overrides=[
            Parameter('recorder.output', value=str(tmp_path / 'bag')),
            Parameter('recorder.storage', value='rosbag1')])
    assert not (tmp_path / 'bag').exists()


def test_the_file_limits_reach_the_writer(context, tmp_path):
    recorder = Recorder(context=context, parameter_overrides=[
        Parameter('recorder.output', value=str(tmp_path / 'bag')),
        Parameter('recorder.max_bag_size', value=5_000_000),
        Parameter('recorder.max_bag_duration', value=60)])
    try:
        assert recorder.writer.max_bag_size == 5_000_000
        assert recorder.writer.max_bag_duration_ns == 60_000_000_000
    finally:
        recorder.close()
        recorder.destroy_node()
    # and by default one file, whatever its size or span
    recorder = Recorder(context=context, parameter_overrides=[
        Parameter('recorder.output', value=str(tmp_path / 'default'))])
    try:
        assert recorder.writer.max_bag_size == recorder.writer.max_bag_duration_ns == 0
    finally:
        recorder.close()
        recorder.destroy_node()


@pytest.mark.parametrize('name,value,reason', [
    ('recorder.max_bag_size', -1, 'recorder.max_bag_size must be >= 0, got -1'),
    ('recorder.max_bag_duration', 1.5, 'recorder.max_bag_duration must be of type int'),
])
def test_a_bad_file_limit_is_rejected_with_a_reason(context, tmp_path, name, value, reason):
    with pytest.raises(RecorderError, match=reason):
        Recorder(context=context, parameter_overrides=[
            Parameter('recorder.output', value=str(tmp_path / 'bag')),
            Parameter(name, value=value)])
    assert not (tmp_path / 'bag').exists()


def test_existing_output_is_rejected(context, tmp_path):
    (tmp_path / 'bag').mkdir()
    with pytest.raises(RecorderError, match='exists already'):
        Recorder(context=context, parameter_overrides=[
            Parameter('recorder.output', value=str(tmp_path / 'bag'))])


class IdleExecutor:
    """An executor whose turns run a timer, never a subscription (as a busy node's may)."""

    def spin_once(self, timeout_sec=None):
        time.sleep(0.001)


def gait_json(samples: int = 10, period_ns: int = 100_000_000, cycles: int = 0) -> str:
    step = period_ns // samples
    return json.dumps({'start_ns': 0, 'first_cycle': 0, 'run': 't', 'cycles': cycles,
                       'schedule': {'period_ns': period_ns,
                                    'offsets_ns': list(range(0, period_ns, step))}})


def publish_setpoints(pub, stamps):
    for stamp in stamps:
        msg = JointState(name=['segment_0'], position=[1.0])
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
        pub.publish(msg)


def test_wind_down_takes_every_sample_the_readers_hold(context, tmp_path):
    """A stop with samples still in the readers writes them all, whatever the executor runs."""
    talker = rclpy.create_node('talker', context=context)
    pub = talker.create_publisher(JointState, '/crawler/setpoints', RELIABLE)
    recorder = Recorder(context=context, parameter_overrides=[
        Parameter('recorder.output', value=str(tmp_path / 'bag'))])
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(talker)  # not the recorder: its readers fill up untaken
    try:
        assert spin_until(executor, lambda: pub.get_subscription_count() > 0, 10.0)
        publish_setpoints(pub, [k * 10_000_000 for k in range(900)])
        assert pub.wait_for_all_acked(rclpy.duration.Duration(seconds=10.0))
        assert recorder.writer.counts.get('/crawler/setpoints', 0) == 0
        recorder.wind_down(IdleExecutor())
        assert recorder.writer.counts['/crawler/setpoints'] == 900
    finally:
        executor.shutdown()
        recorder.close()
        talker.destroy_node()
        recorder.destroy_node()


def test_missing_samples_are_reported_on_diagnostics_and_at_exit(
        context, tmp_path, capfd):
    bag = tmp_path / 'bag'
    talker = rclpy.create_node('talker', context=context)
    gait_pub = talker.create_publisher(String, '/crawler/gait', LATCHED)
    gait_pub.publish(String(data=gait_json()))
    pub = talker.create_publisher(JointState, '/crawler/setpoints', RELIABLE)
    # seven setpoints from the 21st left out, as a loss would (nodes/faults.py)
    dropped = RecorderFaults(drop='/crawler/setpoints:20:7')
    recorder = Recorder(faults=dropped, context=context, parameter_overrides=[
        Parameter('recorder.output', value=str(bag))])
    executor, health = spun_with_health(context, talker, recorder)

    def values():
        return {kv.key: kv.value for kv in health[-1].status[0].values} if health else {}
    try:
        assert spin_until(executor, lambda: pub.get_subscription_count() > 0, 10.0)
        assert spin_until(executor, lambda: recorder.timeline, 10.0)
        publish_setpoints(pub, [k * 10_000_000 for k in range(60)])
        assert spin_until(executor, lambda: values().get('setpoints_recorded') == '53', 15.0)
    finally:
        stop(executor, recorder)
    status = health[-1].status[0]
    assert status.level == DiagnosticStatus.WARN and '7 scheduled samples missing' in \
        status.message
    assert values()['setpoints_missing'] == '7' and values()['missing'] == '7'
    assert values()['first_gap'].startswith('setpoints 7 from 0.200000000 s to 0.260000000 s')
    custom = yaml.safe_load((bag / 'metadata.yaml').read_text())[
        'rosbag2_bagfile_information']['custom_data']
    assert custom['recorder_missing'] == '7' and custom['recorder_complete'] == 'false'
    assert 'recorded setpoints: 53 of 60, 7 missing' in capfd.readouterr().err


@pytest.mark.parametrize('topic, level', [('/crawler/markers', 'WARN'),
                                          ('/crawler/odom', 'ERROR')])
def test_samples_lost_by_dds_are_said_at_exit_an_error_only_on_a_stamped_stream(
        context, tmp_path, capfd, topic, level):
    recorder = Recorder(context=context, parameter_overrides=[
        Parameter('recorder.output', value=str(tmp_path / 'bag'))])
    try:
        recorder._on_lost(topic, types.SimpleNamespace(total_count_change=3))
    finally:
        recorder.close()
        recorder.destroy_node()
    said = [line for line in capfd.readouterr().err.splitlines()
            if 'reported lost by DDS' in line]
    assert len(said) == 1 and said[0].startswith(f'[{level}]') and f'{topic} 3' in said[0]


def test_fault_hooks_need_the_test_flag_as_well():
    env = {'CRAWLER_RECORDER_DROP': '/crawler/setpoints:20:7'}
    faults, warning = recorder_faults(env)
    assert not faults.drop('/crawler/setpoints') and 'CRAWLER_FAULTS=1' in warning
    faults, warning = recorder_faults(dict(env, CRAWLER_FAULTS='1'))
    assert warning == '' and [faults.drop('/crawler/setpoints') for _ in range(28)] == (
        [False] * 20 + [True] * 7 + [False])
    with pytest.raises(ValueError, match='bad fault hook'):
        recorder_faults({'CRAWLER_RECORDER_STALL': 'often', 'CRAWLER_FAULTS': '1'})


class Crawler:
    """A peer in the recorder's namespace: its heartbeat, a gait, setpoints every 10 ms."""

    def __init__(self, context, gait=True):
        from crawler_ros.nodes.liveness import heartbeat
        from crawler_ros.nodes.qos import LATCHED_QOS, SETPOINT_QOS
        self.node = rclpy.create_node('gait_generator', namespace='crawler', context=context)
        heartbeat(self.node)
        if gait:
            self.node.create_publisher(String, '/crawler/gait', LATCHED_QOS).publish(
                String(data=gait_json()))
        # transient local, 10 000 deep: a reader made again gets what it missed
        self.pub = self.node.create_publisher(JointState, '/crawler/setpoints', SETPOINT_QOS)
        self.sent = 0
        self.node.create_timer(0.01, self._send)

    def _send(self):
        if self.pub.get_subscription_count():
            publish_setpoints(self.pub, [self.sent * 10_000_000])
            self.sent += 1


def deaf_recorder(context, tmp_path, deaf):
    """Make a recorder with the deaf fault, a peer, a /diagnostics listener, one executor."""
    crawler = Crawler(context)
    recorder = Recorder(faults=RecorderFaults(deaf=deaf), context=context, parameter_overrides=[
        Parameter('recorder.output', value=str(tmp_path / 'bag'))])
    health = []
    listener = rclpy.create_node('listener', context=context)
    listener.create_subscription(
        DiagnosticArray, '/diagnostics',
        lambda msg: health.extend(s for s in msg.status if 'recorder' in s.name), 100)
    executor = SingleThreadedExecutor(context=context)
    for node in (crawler.node, recorder, listener):
        executor.add_node(node)
    return crawler, recorder, health, executor


def stop(executor, recorder):
    """Close the bag and destroy every node (a writer left alive would feed the next test)."""
    nodes = executor.get_nodes()
    executor.shutdown()
    path = recorder.close()
    for node in nodes:
        node.destroy_node()
    return path


def states(executor, recorder, until, timeout):
    """Spin; return {hearing state: monotonic time it was first seen} once `until` is seen."""
    seen = {}
    end = time.monotonic() + timeout
    while time.monotonic() < end and until not in seen:
        executor.spin_once(timeout_sec=0.01)
        seen.setdefault(recorder.hearing.state, time.monotonic())
    return seen


def custom_data(bag):
    return yaml.safe_load((bag / 'metadata.yaml').read_text())[
        'rosbag2_bagfile_information']['custom_data']


# The recorder's own timers run late on a loaded machine: its checks may come this much
# after they are due (the bound is the recorder's, DEAF_AFTER + CHECK, on its own clock).
SCHEDULING = 0.5


def test_a_deaf_recorder_notices_it_heals_and_says_so(context, tmp_path):
    from crawler_ros.nodes import hearing
    # deaf (everything received dropped) from 2 s after its start, until its first heal
    crawler, recorder, health, executor = deaf_recorder(context, tmp_path, '2:1')
    try:
        seen = states(executor, recorder, hearing.HEALED, 30.0)
        assert hearing.HEALED in seen, seen
        # the last heartbeat before the deafness came at most a heartbeat before it began
        deaf_from = recorder.faults.deaf_from
        noticed = seen[hearing.HEALING] - deaf_from
        assert 0.0 < noticed <= hearing.DEAF_AFTER + hearing.CHECK + SCHEDULING, seen
        assert seen[hearing.HEALED] - seen[hearing.HEALING] <= hearing.HEAL_WAIT, seen
        sent = crawler.sent
        assert spin_until(executor, lambda: recorder.tracks['/crawler/setpoints'].received
                          >= sent and health and 'healed' in health[-1].message, 10.0)
    finally:
        stop(executor, recorder)
    said = [(s.level, s.message, {kv.key: kv.value for kv in s.values}) for s in health]
    warned = [m for level, m, v in said if level == DiagnosticStatus.WARN
              and v['hearing'] == 'healing']
    assert warned and 'deaf: nothing from 1 live peer(s)' in warned[0], said
    assert said[-1][0] == DiagnosticStatus.OK and said[-1][2]['healed'] == '1', said[-1]
    assert 'healed 1 time(s) by recreating the readers' in said[-1][1]
    # what the deaf reader dropped came again from the writer's history: nothing missing
    custom = custom_data(tmp_path / 'bag')
    assert custom['recorder_hearing'] == 'healed'
    assert custom['recorder_complete'] == 'true' and custom['recorder_missing'] == '0'


def test_a_recorder_that_cannot_heal_is_an_error(context, tmp_path, capfd):
    from crawler_ros.nodes import hearing
    crawler, recorder, health, executor = deaf_recorder(context, tmp_path, '1:0')
    try:
        seen = states(executor, recorder, hearing.NOT_HEALED, 40.0)
        assert hearing.NOT_HEALED in seen, seen
        bound = hearing.DEAF_AFTER + hearing.CHECK + hearing.HEALS * (hearing.HEAL_WAIT
                                                                      + hearing.CHECK)
        assert seen[hearing.NOT_HEALED] - recorder.faults.deaf_from <= bound + SCHEDULING
        assert recorder.hearing.heals == hearing.HEALS
        assert spin_until(executor, lambda: health and health[-1].level ==
                          DiagnosticStatus.ERROR, 5.0)
    finally:
        stop(executor, recorder)
    assert health[-1].message.endswith(
        f'readers recreated {hearing.HEALS} times without effect'), health[-1].message
    assert custom_data(tmp_path / 'bag')['recorder_hearing'] == 'deaf'
    said = [line for line in capfd.readouterr().err.splitlines() if 'hearing: deaf:' in line]
    assert len(said) == 1 and said[0].startswith('[ERROR]'), said


def test_without_a_schedule_completeness_is_unknown_and_said(context, tmp_path):
    crawler = Crawler(context, gait=False)
    recorder = Recorder(context=context, parameter_overrides=[
        Parameter('recorder.output', value=str(tmp_path / 'bag'))])
    executor, health = spun_with_health(context, crawler.node, recorder)

    def last():
        return [s for m in health for s in m.status if 'recorder' in s.name][-1:]
    try:
        assert spin_until(executor, lambda: recorder.writer.counts.get('/crawler/setpoints', 0)
                          >= 20 and last() and 'no schedule' in last()[0].message, 15.0)
    finally:
        stop(executor, recorder)
    status = last()[0]
    values = {kv.key: kv.value for kv in status.values}
    assert status.level == DiagnosticStatus.WARN and values['complete'] == 'unknown'
    assert 'no schedule known (no /crawler/gait): completeness unknown' in status.message
    assert custom_data(tmp_path / 'bag')['recorder_complete'] == 'unknown'


def test_data_from_live_peers_is_hearing_a_silence_is_not(context):
    # a recorder busy with a backlog takes its data before the heartbeats queued behind
    # it: 20 s of data without a heartbeat is not deafness; then 3 s of nothing is
    from crawler_ros.nodes import hearing
    node = rclpy.create_node('recorder', namespace='crawler', context=context)
    now, heals = [0.0], []
    ear = hearing.Hearing(node, lambda: heals.append(now[0]), clock=lambda: now[0])
    ear.discover(['/crawler/simulator/_alive'])
    peer = ear.peers['/crawler/simulator/_alive']
    peer.live = peer.matched = 1  # DDS said its writer is matched and live
    try:
        while now[0] < 20.0:
            now[0] += hearing.CHECK
            ear.heard()
            ear.check()
        assert not heals and ear.state == hearing.OK
        while not heals and now[0] < 30.0:
            now[0] += hearing.CHECK
            ear.check()
        assert heals and heals[0] - 20.0 <= hearing.DEAF_AFTER + hearing.CHECK, heals
        assert ear.state == hearing.HEALING
        now[0] += hearing.CHECK
        ear.heard()
        assert ear.state == hearing.HEALED and ear.healed == 1
    finally:
        node.destroy_node()


def test_a_stopping_node_withdraws_its_heartbeat(context):
    # its peers see it gone at once, not live and silent through its wind-down, and a
    # wind-down that spins does not publish on the destroyed writer
    from crawler_ros.nodes import hearing
    from crawler_ros.nodes.liveness import LEASE, heartbeat, withdraw_heartbeat
    executor = SingleThreadedExecutor(context=context)
    # the peer's lease would outlive its beats, as in a process of its own
    with own_participant(domain_id(1)) as (peer_context, peer_executor):
        peer = rclpy.create_node('simulator', namespace='crawler', context=peer_context)
        node = rclpy.create_node('recorder', namespace='crawler', context=context)
        heartbeat(peer)
        ear = hearing.Hearing(node, lambda: None)
        ear.discover(['/crawler/simulator/_alive'])
        peer_executor.add_node(peer)
        executor.add_node(node)
        both = SpunInTurn(peer_executor, executor)
        try:
            assert spin_until(both, lambda: ear.live() == 1, 10.0)
            withdraw_heartbeat(peer)
            # well inside a lease: the writer is unmatched, not left to lapse
            assert spin_until(both, lambda: ear.live() == 0, 0.5 * LEASE)
            end = time.monotonic() + 1.5  # three heartbeat periods: the timer is gone too
            while time.monotonic() < end:
                both.spin_once(timeout_sec=0.05)
        finally:
            executor.shutdown()
            for each in (peer, node):
                each.destroy_node()
